#include "output/output_files.h"

#include "output/number_format.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace flotsam::cli {

namespace {

std::string systemError(const std::filesystem::path& path, const char* what) {
  return std::string("cannot ") + what + " " + path.string() + ": " + std::strerror(errno);
}

}  // namespace

CsvFile::~CsvFile() {
  if (m_fd >= 0) ::close(m_fd);
}

Result<void> CsvFile::open(const std::filesystem::path& path, std::string_view header) {
  m_path = path;
  m_size = 0;
  errno = 0;
  m_fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0666);
  if (m_fd < 0) return fail(systemError(path, "create"));
  return writeLine(header);
}

Result<void> CsvFile::openToContinue(const std::filesystem::path& path, std::uint64_t size) {
  m_path = path;
  m_size = 0;
  errno = 0;
  m_fd = ::open(path.c_str(), O_WRONLY | O_CLOEXEC);
  if (m_fd < 0) return fail(systemError(path, "continue"));
  const off_t end = ::lseek(m_fd, 0, SEEK_END);
  if (end < 0 || std::uint64_t(end) < size) {
    std::string error = path.string() + ": shorter (" + std::to_string(end < 0 ? 0 : end) +
                        " bytes) than when the checkpoint was written (" + std::to_string(size) +
                        " bytes): not the run the checkpoint belongs to";
    ::close(m_fd);
    m_fd = -1;
    return fail(std::move(error));
  }
  if (::ftruncate(m_fd, off_t(size)) != 0 || ::lseek(m_fd, off_t(size), SEEK_SET) < 0)
    return fail(systemError(path, "cut back"));
  m_size = size;
  return {};
}

Result<void> CsvFile::writeLine(std::string_view line) {
  std::string row;
  row.reserve(line.size() + 1);
  row += line;
  row += '\n';
  return writeRows(row);
}

Result<void> CsvFile::writeRows(std::string_view rows) {
  if (m_fd < 0) return fail("cannot write " + m_path.string() + ": the file is not open");
  std::size_t done = 0;
  while (done < rows.size()) {
    const ssize_t n = ::pwrite(m_fd, rows.data() + done, rows.size() - done, off_t(m_size + done));
    if (n > 0) {
      done += std::size_t(n);
      continue;
    }
    if (n < 0 && errno == EINTR) continue;
    if (n == 0) errno = ENOSPC;  // no progress and no reason: treat as a full disk
    std::string error = systemError(m_path, "write");
    // Take back the part of the rows that reached the file.
    if (done > 0 && ::ftruncate(m_fd, off_t(m_size)) != 0)
      error += std::string(" (and it could not be cut back to its last whole row: ") +
               std::strerror(errno) + ")";
    else
      error += " (the file ends at its last whole row)";
    return fail(std::move(error));
  }
  m_size += rows.size();
  return {};
}

bool CsvFile::cutBack(std::uint64_t size) {
  if (m_fd < 0 || size > m_size || ::ftruncate(m_fd, off_t(size)) != 0) return false;
  m_size = size;
  return true;
}

Result<void> CsvFile::close() {
  if (m_fd < 0) return {};
  errno = 0;
  const bool ok = ::close(m_fd) == 0;
  m_fd = -1;
  if (!ok) return fail(systemError(m_path, "write"));
  return {};
}

Result<void> writeFileAtomically(const std::filesystem::path& path, std::string_view text) {
  std::filesystem::path tmp = path;
  tmp += ".tmp";
  errno = 0;
  std::FILE* f = std::fopen(tmp.c_str(), "wb");
  if (!f) return fail(systemError(tmp, "create"));
  const bool written = std::fwrite(text.data(), 1, text.size(), f) == text.size();
  const bool closed = std::fclose(f) == 0;
  if (!written || !closed) {
    std::string error = systemError(tmp, "write");
    std::remove(tmp.c_str());
    return fail(std::move(error));
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::string error =
        "cannot rename " + tmp.string() + " to " + path.string() + ": " + ec.message();
    std::remove(tmp.c_str());
    return fail(std::move(error));
  }
  return {};
}

}  // namespace flotsam::cli
