#pragma once
// Private to flotsam::scene: files as a run and a sweep write them: CSV
// files written row by row so that a run that stops early leaves valid
// files, each row whole or not at all, and files replaced whole through a
// temporary and a rename (summary.json, frames). What the rows hold is the
// run's (run/csv_rows.h).

#include <flotsam/result.h>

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

  /// Creates (or truncates) `path` and writes `header`; the error says why not.
  [[nodiscard]] Result<void> open(const std::filesystem::path& path, std::string_view header);
  /// Opens the existing `path` to continue it (a resumed run): cut back to
  /// its first `size` bytes, the rows after them taken back. An error
  /// (naming the file) when it is missing or shorter than `size`.
  [[nodiscard]] Result<void> openToContinue(const std::filesystem::path& path, std::uint64_t size);
  /// Writes one line (a newline is added); the error says why not.
  [[nodiscard]] Result<void> writeLine(std::string_view line);
  /// Writes `rows`, lines each ending in a newline, all of them or none:
  /// on failure the file is cut back to its length before the call, and
  /// the error names the file and the system's reason.
  [[nodiscard]] Result<void> writeRows(std::string_view rows);
  /// Bytes in the file: the header and the whole rows written.
  [[nodiscard]] std::uint64_t size() const { return m_size; }
  /// Cuts the file back to `size` bytes (≤ size(), the value size() had
  /// after some earlier write), taking back the rows written since.
  /// False when the system refuses.
  bool cutBack(std::uint64_t size);
  /// Closes the file; an error when it could not be closed cleanly.
  [[nodiscard]] Result<void> close();

 private:
  int m_fd = -1;
  std::uint64_t m_size = 0;  // bytes of whole rows in the file
  std::filesystem::path m_path;
};

/// Writes `text` to `path` through `path.tmp` and a rename, so that readers
/// see the old file or the new one, never half of one; on failure the
/// temporary is removed, `path` is left as it was and the error says why.
[[nodiscard]] Result<void> writeFileAtomically(const std::filesystem::path& path,
                                               std::string_view text);

}  // namespace flotsam::cli
