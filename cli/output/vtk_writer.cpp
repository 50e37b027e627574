// VTK XML file format, "VTK File Formats" (Kitware), UnstructuredGrid and
// Collection. Arrays go to the appended section, raw: each is a UInt64 byte
// count and the bytes, one after another, and an array's `offset` is where
// its count starts, counted from the byte after the section's leading '_'
// (header_type="UInt64" needs version 1.0). Inline base64 would cost a third
// more bytes and an encoding pass; zlib gains little on particle positions
// and velocities, whose low bits are noise.

#include "output/vtk_writer.h"

#include "output/number_format.h"
#include "output/output_files.h"

#include <fcntl.h>
#include <unistd.h>

#include <bit>
#include <cerrno>
#include <cstdint>
#include <cstring>
#include <limits>

namespace flotsam::cli {

namespace {

constexpr const char* kRealType = sizeof(Real) == 4 ? "Float32" : "Float64";
constexpr const char* kByteOrder =
    std::endian::native == std::endian::little ? "LittleEndian" : "BigEndian";
static_assert(sizeof(Vec3) == 3 * sizeof(Real), "Vec3 must be three packed Reals");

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

// The XML part of a file and its appended section, built side by side.
class AppendedFile {
 public:
  // A DataArray tag in the XML whose bytes go to the appended section.
  void addArray(const char* type, std::string_view name, int components, std::size_t tuples,
                const void* data, std::size_t bytes, const char* indent = "        ") {
    xml += indent;
    xml += "<DataArray type=\"";
    xml += type;
    xml += "\"";
    if (!name.empty()) xml += " Name=\"" + xmlEscape(name) + "\"";
    if (components > 1) xml += " NumberOfComponents=\"" + std::to_string(components) + "\"";
    if (tuples > 0) xml += " NumberOfTuples=\"" + std::to_string(tuples) + "\"";
    xml += " format=\"appended\" offset=\"" + std::to_string(m_data.size()) + "\"/>\n";
    const std::uint64_t header = bytes;
    const auto* b = static_cast<const char*>(data);
    m_data.append(reinterpret_cast<const char*>(&header), sizeof header);
    if (bytes > 0) m_data.append(b, bytes);
  }

  // The whole file: the XML, then the section, then the closing tags.
  [[nodiscard]] std::string finish() {
    xml += "  <AppendedData encoding=\"raw\">\n   _";
    xml += m_data;
    xml += "\n  </AppendedData>\n</VTKFile>\n";
    return std::move(xml);
  }

  std::string xml;

 private:
  std::string m_data;
};

}  // namespace

Result<void> writeVtuPoints(const std::filesystem::path& path, std::span<const Vec3> points,
                            std::span<const VtkPointData> data,
                            std::span<const VtkFieldValue> fields) {
  const std::size_t n = points.size();
  for (const VtkPointData& d : data) {
    const std::size_t count =
        std::visit([](const auto& values) { return values.size(); }, d.values);
    if (d.components < 1 || count != n * std::size_t(d.components))
      return fail("point data \"" + d.name + "\" has " + std::to_string(count) + " values for " +
                  std::to_string(n) + " points");
  }
  if (n > std::size_t(std::numeric_limits<std::int32_t>::max()))
    return fail("cannot write " + path.string() + ": " + std::to_string(n) +
                " points, more than a .vtu file's Int32 cell indices reach");

  AppendedFile f;
  std::string& xml = f.xml;
  xml += "<?xml version=\"1.0\"?>\n";
  xml += "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"";
  xml += kByteOrder;
  xml += "\" header_type=\"UInt64\">\n  <UnstructuredGrid>\n";
  if (!fields.empty()) {
    xml += "    <FieldData>\n";
    for (const VtkFieldValue& v : fields)
      f.addArray("Float64", v.name, 1, 1, &v.value, sizeof v.value, "      ");
    xml += "    </FieldData>\n";
  }
  xml += "    <Piece NumberOfPoints=\"" + std::to_string(n) + "\" NumberOfCells=\"" +
         std::to_string(n) + "\">\n";

  xml += "      <PointData";
  for (const VtkPointData& d : data)
    if (d.components == 1 && std::holds_alternative<std::span<const Real>>(d.values)) {
      xml += " Scalars=\"" + xmlEscape(d.name) + "\"";
      break;
    }
  for (const VtkPointData& d : data)
    if (d.components == 3) {
      xml += " Vectors=\"" + xmlEscape(d.name) + "\"";
      break;
    }
  xml += ">\n";
  for (const VtkPointData& d : data) {
    if (const auto* reals = std::get_if<std::span<const Real>>(&d.values))
      f.addArray(kRealType, d.name, d.components, 0, reals->data(), reals->size_bytes());
    else if (const auto* ints = std::get_if<std::span<const std::uint32_t>>(&d.values))
      f.addArray("UInt32", d.name, d.components, 0, ints->data(), ints->size_bytes());
  }
  xml += "      </PointData>\n";

  xml += "      <Points>\n";
  f.addArray(kRealType, "", 3, 0, points.data(), n * sizeof(Vec3));
  xml += "      </Points>\n";

  // One vertex cell (VTK_VERTEX = 1) per point; Int32 indices, half the
  // bytes of Int64 for the same files.
  std::vector<std::int32_t> ids(n);
  for (std::size_t i = 0; i < n; ++i) ids[i] = std::int32_t(i);
  xml += "      <Cells>\n";
  f.addArray("Int32", "connectivity", 1, 0, ids.data(), n * sizeof(std::int32_t));
  for (std::size_t i = 0; i < n; ++i) ids[i] = std::int32_t(i + 1);
  f.addArray("Int32", "offsets", 1, 0, ids.data(), n * sizeof(std::int32_t));
  const std::vector<std::uint8_t> types(n, 1);
  f.addArray("UInt8", "types", 1, 0, types.data(), n);
  xml += "      </Cells>\n";

  xml += "    </Piece>\n  </UnstructuredGrid>\n";
  return writeFileAtomically(path, f.finish());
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

Result<void> PvdCollection::open(const std::filesystem::path& path) {
  close();
  m_path = path;
  m_size = 0;
  errno = 0;
  m_fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0666);
  if (m_fd < 0) return fail("cannot create " + path.string() + ": " + std::strerror(errno));
  std::string xml =
      "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"";
  xml += kByteOrder;
  xml += "\">\n  <Collection>\n";
  xml += kPvdTrailer;
  if (!writeAllAt(m_fd, xml, 0))
    return fail("cannot write " + path.string() + ": " + std::strerror(errno));
  m_size = xml.size();
  return {};
}

Result<void> PvdCollection::add(double time, std::string_view file) {
  std::string xml = "    <DataSet timestep=\"";
  appendNumber(xml, time);
  xml += "\" group=\"\" part=\"0\" file=\"" + xmlEscape(file) + "\"/>\n";
  xml += kPvdTrailer;
  if (m_fd < 0) return fail("cannot write " + m_path.string() + ": the file is not open");
  // The new entry and the trailer replace the old trailer.
  const std::uint64_t at = m_size - kPvdTrailer.size();
  errno = 0;
  if (!writeAllAt(m_fd, xml, at)) {
    std::string error = "cannot write " + m_path.string() + ": " + std::strerror(errno);
    // The old trailer's bytes were the file's before, so they can be written
    // again on a full disk; then the part of the entry past them goes.
    if (!writeAllAt(m_fd, kPvdTrailer, at) || ::ftruncate(m_fd, off_t(m_size)) != 0)
      error += " (and it could not be put back as it was)";
    return fail(std::move(error));
  }
  m_size = at + xml.size();
  return {};
}

}  // namespace flotsam::cli
