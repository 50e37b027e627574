#include "output_files.h"

#include "number_format.h"

#include <cerrno>
#include <cstring>

namespace flotsam::cli {

namespace {

std::string systemError(const std::filesystem::path& path, const char* what) {
  return std::string("cannot ") + what + " " + path.string() + ": " + std::strerror(errno);
}

}  // namespace

CsvFile::~CsvFile() {
  if (m_file) std::fclose(m_file);
}

bool CsvFile::open(const std::filesystem::path& path, std::string_view header, std::string& error) {
  m_path = path;
  errno = 0;
  m_file = std::fopen(path.c_str(), "wb");
  if (!m_file) {
    error = systemError(path, "create");
    return false;
  }
  return writeLine(header, error);
}

bool CsvFile::writeLine(std::string_view line, std::string& error) {
  errno = 0;
  if (!m_file || std::fwrite(line.data(), 1, line.size(), m_file) != line.size() ||
      std::fputc('\n', m_file) == EOF || std::fflush(m_file) != 0) {
    error = systemError(m_path, "write");
    return false;
  }
  return true;
}

bool CsvFile::close(std::string& error) {
  if (!m_file) return true;
  errno = 0;
  const bool ok = std::fclose(m_file) == 0;
  m_file = nullptr;
  if (!ok) error = systemError(m_path, "write");
  return ok;
}

std::string formatFluidRow(const FluidRow& row) {
  std::string s;
  s.reserve(256);
  const auto num = [&](double v) {
    appendNumber(s, v);
    s += ',';
  };
  const auto real = [&](Real v) {
    appendNumber(s, v);
    s += ',';
  };
  const auto count = [&](unsigned long long v) {
    appendInteger(s, v);
    s += ',';
  };
  num(row.time);
  count(row.step);
  num(row.dt);
  count(row.fluidParticles);
  count(row.boundaryParticles);
  num(row.avgDensityError);
  num(row.maxDensityError);
  count(static_cast<unsigned long long>(row.solverIterations < 0 ? 0 : row.solverIterations));
  num(row.maxSpeed);
  num(row.kineticEnergy);
  for (int a = 0; a < 3; ++a) real(row.lo[a]);
  for (int a = 0; a < 3; ++a) real(row.hi[a]);
  count(row.rescuedParticles);
  s.pop_back();  // the last comma
  return s;
}

bool writeFileAtomically(const std::filesystem::path& path, std::string_view text,
                         std::string& error) {
  std::filesystem::path tmp = path;
  tmp += ".tmp";
  errno = 0;
  std::FILE* f = std::fopen(tmp.c_str(), "wb");
  if (!f) {
    error = systemError(tmp, "create");
    return false;
  }
  const bool written = std::fwrite(text.data(), 1, text.size(), f) == text.size();
  const bool closed = std::fclose(f) == 0;
  if (!written || !closed) {
    error = systemError(tmp, "write");
    std::remove(tmp.c_str());
    return false;
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    error = "cannot rename " + tmp.string() + " to " + path.string() + ": " + ec.message();
    std::remove(tmp.c_str());
    return false;
  }
  return true;
}

}  // namespace flotsam::cli
