// PLY ("Polygon File Format", Turk 1994), binary_little_endian 1.0: the
// header's properties, then each vertex's values packed in their order.
#include "output/ply_writer.h"

#include "output/number_format.h"
#include "output/output_files.h"

#include <bit>
#include <cstring>

namespace flotsam::cli {

namespace {

constexpr const char* kRealType = sizeof(Real) == 4 ? "float" : "double";

template <class T>
void appendLittleEndian(std::string& out, T value) {
  static_assert(std::endian::native == std::endian::little ||
                std::endian::native == std::endian::big);
  char bytes[sizeof(T)];
  std::memcpy(bytes, &value, sizeof(T));
  if constexpr (std::endian::native == std::endian::big)
    for (std::size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(bytes[i], bytes[sizeof(T) - 1 - i]);
  out.append(bytes, sizeof(T));
}

// Property names are one word in a PLY header.
std::string word(std::string_view name) {
  std::string out(name);
  for (char& c : out)
    if (c == ' ' || c == '\n' || c == '\r' || c == '\t') c = '_';
  return out.empty() ? std::string("unnamed") : out;
}

}  // namespace

Result<void> writePlyPoints(const std::filesystem::path& path, std::span<const Vec3> points,
                            std::span<const VtkPointData> data,
                            std::span<const VtkFieldValue> fields) {
  const std::size_t n = points.size();
  std::size_t vertexBytes = sizeof(Vec3);
  for (const VtkPointData& d : data) {
    const std::size_t count =
        std::visit([](const auto& values) { return values.size(); }, d.values);
    if ((d.components != 1 && d.components != 3) || count != n * std::size_t(d.components))
      return fail("point data \"" + d.name + "\" has " + std::to_string(count) + " values for " +
                  std::to_string(n) + " points");
    vertexBytes += std::visit([](const auto& v) { return v.size_bytes(); }, d.values) /
                   std::max<std::size_t>(n, 1);
  }

  std::string out = "ply\nformat binary_little_endian 1.0\ncomment flotsam\n";
  for (const VtkFieldValue& f : fields) {
    out += "comment " + word(f.name) + " ";
    appendNumber(out, f.value);
    out += '\n';
  }
  out += "element vertex " + std::to_string(n) + "\n";
  out += std::string("property ") + kRealType + " x\nproperty " + kRealType + " y\nproperty " +
         kRealType + " z\n";
  for (const VtkPointData& d : data) {
    const char* type = std::holds_alternative<std::span<const Real>>(d.values) ? kRealType : "uint";
    if (d.components == 1) {
      out += std::string("property ") + type + " " + word(d.name) + "\n";
    } else {
      for (const char* axis : {"_x", "_y", "_z"})
        out += std::string("property ") + type + " " + word(d.name) + axis + "\n";
    }
  }
  out += "end_header\n";
  out.reserve(out.size() + n * vertexBytes);
  for (std::size_t i = 0; i < n; ++i) {
    for (int c = 0; c < 3; ++c) appendLittleEndian(out, points[i][c]);
    for (const VtkPointData& d : data) {
      const std::size_t k = std::size_t(d.components);
      if (const auto* reals = std::get_if<std::span<const Real>>(&d.values)) {
        for (std::size_t c = 0; c < k; ++c) appendLittleEndian(out, (*reals)[i * k + c]);
      } else if (const auto* ints = std::get_if<std::span<const std::uint32_t>>(&d.values)) {
        for (std::size_t c = 0; c < k; ++c) appendLittleEndian(out, (*ints)[i * k + c]);
      }
    }
  }
  return writeFileAtomically(path, out);
}

}  // namespace flotsam::cli
