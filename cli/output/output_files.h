#pragma once
// Private to flotsam::scene: files as a run and a sweep write them: CSV
// files written row by row so that a run that stops early leaves valid
// files, each row whole or not at all, and files replaced whole through a
// temporary and a rename (summary.json, frames). What the rows hold is the
// run's (run/csv_rows.h).

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <string>
#include <string_view>

namespace flotsam::cli {

/// A CSV file written row by row, unbuffered: each call hands its rows to
/// the system in one write, so a process killed between calls leaves whole
/// rows. When a write fails (a full disk, a file-size limit) the file is cut
/// back to the end of the last rows that were written whole.
class CsvFile {
 public:
  CsvFile() = default;
  ~CsvFile();
  CsvFile(const CsvFile&) = delete;
  CsvFile& operator=(const CsvFile&) = delete;

  /// Creates (or truncates) `path` and writes `header`. False and `error` on failure.
  [[nodiscard]] bool open(const std::filesystem::path& path, std::string_view header,
                          std::string& error);
  /// Opens the existing `path` to continue it (a resumed run): cut back to
  /// its first `size` bytes, the rows after them taken back. False and
  /// `error` (naming the file) when it is missing or shorter than `size`.
  [[nodiscard]] bool openToContinue(const std::filesystem::path& path, std::uint64_t size,
                                    std::string& error);
  /// Writes one line (a newline is added). False and `error` on failure.
  [[nodiscard]] bool writeLine(std::string_view line, std::string& error);
  /// Writes `rows`, lines each ending in a newline, all of them or none:
  /// on failure the file is cut back to its length before the call. False
  /// and `error` (naming the file and the system's reason) on failure.
  [[nodiscard]] bool writeRows(std::string_view rows, std::string& error);
  /// Bytes in the file: the header and the whole rows written.
  [[nodiscard]] std::uint64_t size() const { return m_size; }
  /// Cuts the file back to `size` bytes (≤ size(), the value size() had
  /// after some earlier write), taking back the rows written since.
  /// False when the system refuses.
  bool cutBack(std::uint64_t size);
  /// Closes the file; false and `error` when it could not be closed cleanly.
  [[nodiscard]] bool close(std::string& error);

 private:
  int m_fd = -1;
  std::uint64_t m_size = 0;  // bytes of whole rows in the file
  std::filesystem::path m_path;
};

/// Writes `text` to `path` through `path.tmp` and a rename, so that readers
/// see the old file or the new one, never half of one; on failure the
/// temporary is removed and `path` is left as it was.
[[nodiscard]] bool writeFileAtomically(const std::filesystem::path& path, std::string_view text,
                                       std::string& error);

}  // namespace flotsam::cli
