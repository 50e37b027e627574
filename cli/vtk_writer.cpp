// VTK XML file format, "VTK File Formats" (Kitware), UnstructuredGrid and
// Collection. Inline binary data is base64 of [UInt64 byte count][bytes],
// encoded as one stream (header_type="UInt64" needs version 1.0).

#include <flotsam/cli/vtk_writer.h>

#include "number_format.h"
#include "output_files.h"

#include <fcntl.h>
#include <unistd.h>

#include <bit>
#include <cerrno>
#include <cstdint>
#include <cstring>

namespace flotsam::cli {

namespace {

constexpr const char* kRealType = sizeof(Real) == 4 ? "Float32" : "Float64";
constexpr const char* kByteOrder =
    std::endian::native == std::endian::little ? "LittleEndian" : "BigEndian";
static_assert(sizeof(Vec3) == 3 * sizeof(Real), "Vec3 must be three packed Reals");

constexpr char kBase64[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";

// Base64 of the byte count followed by the bytes, as one stream.
void appendBinaryArray(std::string& out, const void* data, std::size_t bytes) {
  const std::uint64_t header = bytes;
  std::vector<unsigned char> buf(sizeof header + bytes);
  std::memcpy(buf.data(), &header, sizeof header);
  if (bytes > 0) std::memcpy(buf.data() + sizeof header, data, bytes);
  out.reserve(out.size() + (buf.size() + 2) / 3 * 4 + 1);
  std::size_t i = 0;
  for (; i + 3 <= buf.size(); i += 3) {
    const std::uint32_t v =
        (std::uint32_t(buf[i]) << 16) | (std::uint32_t(buf[i + 1]) << 8) | buf[i + 2];
    out += kBase64[(v >> 18) & 63];
    out += kBase64[(v >> 12) & 63];
    out += kBase64[(v >> 6) & 63];
    out += kBase64[v & 63];
  }
  if (const std::size_t rest = buf.size() - i; rest > 0) {
    std::uint32_t v = std::uint32_t(buf[i]) << 16;
    if (rest == 2) v |= std::uint32_t(buf[i + 1]) << 8;
    out += kBase64[(v >> 18) & 63];
    out += kBase64[(v >> 12) & 63];
    out += rest == 2 ? kBase64[(v >> 6) & 63] : '=';
    out += '=';
  }
}

void appendDataArray(std::string& out, const char* type, const std::string& name, int components,
                     const void* data, std::size_t bytes) {
  out += "        <DataArray type=\"";
  out += type;
  out += "\"";
  if (!name.empty()) out += " Name=\"" + name + "\"";
  if (components > 1) out += " NumberOfComponents=\"" + std::to_string(components) + "\"";
  out += " format=\"binary\">\n          ";
  appendBinaryArray(out, data, bytes);
  out += "\n        </DataArray>\n";
}

// Names come from our code, but keep the XML valid whatever they hold.
std::string xmlEscape(std::string_view text) {
  std::string out;
  for (char c : text) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

}  // namespace

bool writeVtuPoints(const std::filesystem::path& path, std::span<const Vec3> points,
                    std::span<const VtkPointData> data, std::string& error) {
  const std::size_t n = points.size();
  for (const VtkPointData& d : data)
    if (d.components < 1 || d.values.size() != n * std::size_t(d.components)) {
      error = "point data \"" + d.name + "\" has " + std::to_string(d.values.size()) +
              " values for " + std::to_string(n) + " points";
      return false;
    }

  std::string xml;
  xml += "<?xml version=\"1.0\"?>\n";
  xml += "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"";
  xml += kByteOrder;
  xml += "\" header_type=\"UInt64\">\n  <UnstructuredGrid>\n";
  xml += "    <Piece NumberOfPoints=\"" + std::to_string(n) + "\" NumberOfCells=\"" +
         std::to_string(n) + "\">\n";

  xml += "      <PointData";
  for (const VtkPointData& d : data)
    if (d.components == 1) {
      xml += " Scalars=\"" + xmlEscape(d.name) + "\"";
      break;
    }
  for (const VtkPointData& d : data)
    if (d.components == 3) {
      xml += " Vectors=\"" + xmlEscape(d.name) + "\"";
      break;
    }
  xml += ">\n";
  for (const VtkPointData& d : data)
    appendDataArray(xml, kRealType, xmlEscape(d.name), d.components, d.values.data(),
                    d.values.size() * sizeof(Real));
  xml += "      </PointData>\n";

  xml += "      <Points>\n";
  appendDataArray(xml, kRealType, "", 3, points.data(), n * sizeof(Vec3));
  xml += "      </Points>\n";

  // One vertex cell (VTK_VERTEX = 1) per point.
  std::vector<std::int64_t> ids(n);
  for (std::size_t i = 0; i < n; ++i) ids[i] = std::int64_t(i);
  xml += "      <Cells>\n";
  appendDataArray(xml, "Int64", "connectivity", 1, ids.data(), n * sizeof(std::int64_t));
  for (std::size_t i = 0; i < n; ++i) ids[i] = std::int64_t(i + 1);
  appendDataArray(xml, "Int64", "offsets", 1, ids.data(), n * sizeof(std::int64_t));
  const std::vector<std::uint8_t> types(n, 1);
  appendDataArray(xml, "UInt8", "types", 1, types.data(), n);
  xml += "      </Cells>\n";

  xml += "    </Piece>\n  </UnstructuredGrid>\n</VTKFile>\n";
  return writeFileAtomically(path, xml, error);
}

namespace {
constexpr std::string_view kPvdTrailer = "  </Collection>\n</VTKFile>\n";
}

PvdCollection::~PvdCollection() { close(); }

void PvdCollection::close() {
  if (m_fd >= 0) ::close(m_fd);
  m_fd = -1;
}

namespace {

// Writes all of `text` at `offset`; false (errno set) when the system refuses part of it.
bool writeAllAt(int fd, std::string_view text, std::uint64_t offset) {
  std::size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = ::pwrite(fd, text.data() + done, text.size() - done, off_t(offset + done));
    if (n > 0) {
      done += std::size_t(n);
    } else if (n == 0) {
      errno = ENOSPC;
      return false;
    } else if (errno != EINTR) {
      return false;
    }
  }
  return true;
}

}  // namespace

bool PvdCollection::open(const std::filesystem::path& path, std::string& error) {
  close();
  m_path = path;
  m_size = 0;
  errno = 0;
  m_fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0666);
  if (m_fd < 0) {
    error = "cannot create " + path.string() + ": " + std::strerror(errno);
    return false;
  }
  std::string xml =
      "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"";
  xml += kByteOrder;
  xml += "\">\n  <Collection>\n";
  xml += kPvdTrailer;
  if (!writeAllAt(m_fd, xml, 0)) {
    error = "cannot write " + path.string() + ": " + std::strerror(errno);
    return false;
  }
  m_size = xml.size();
  return true;
}

bool PvdCollection::add(double time, std::string_view file, std::string& error) {
  std::string xml = "    <DataSet timestep=\"";
  appendNumber(xml, time);
  xml += "\" group=\"\" part=\"0\" file=\"" + xmlEscape(file) + "\"/>\n";
  xml += kPvdTrailer;
  if (m_fd < 0) {
    error = "cannot write " + m_path.string() + ": the file is not open";
    return false;
  }
  // The new entry and the trailer replace the old trailer.
  const std::uint64_t at = m_size - kPvdTrailer.size();
  errno = 0;
  if (!writeAllAt(m_fd, xml, at)) {
    error = "cannot write " + m_path.string() + ": " + std::strerror(errno);
    // The old trailer's bytes were the file's before, so they can be written
    // again on a full disk; then the part of the entry past them goes.
    if (!writeAllAt(m_fd, kPvdTrailer, at) || ::ftruncate(m_fd, off_t(m_size)) != 0)
      error += " (and it could not be put back as it was)";
    return false;
  }
  m_size = at + xml.size();
  return true;
}

}  // namespace flotsam::cli
