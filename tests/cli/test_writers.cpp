// The output writers: the PNG encoder (decoded here with zlib),
// the preview renderer, the VTK files and the .pvd collection.
#include "output/ply_writer.h"
#include "output/png_writer.h"
#include "output/preview_renderer.h"
#include "output/vtk_writer.h"

#include <gtest/gtest.h>
#include <zlib.h>

#include <unistd.h>

#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <vector>

namespace flotsam::cli {
namespace {

std::uint32_t readU32(const std::vector<std::uint8_t>& b, std::size_t at) {
  return (std::uint32_t(b[at]) << 24) | (std::uint32_t(b[at + 1]) << 16) |
         (std::uint32_t(b[at + 2]) << 8) | b[at + 3];
}

std::string readText(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::filesystem::path tempDir(const char* name) {
  const auto dir = std::filesystem::temp_directory_path() /
                   (std::string(name) + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

std::vector<std::uint8_t> checkedIdat(const std::vector<std::uint8_t>& png, int& width,
                                      int& height) {
  const std::uint8_t signature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
  EXPECT_EQ(std::memcmp(png.data(), signature, 8), 0);
  std::vector<std::uint8_t> idat;
  std::size_t at = 8;
  std::string last;
  while (at + 12 <= png.size()) {
    const std::uint32_t len = readU32(png, at);
    const std::string type(png.begin() + std::ptrdiff_t(at + 4),
                           png.begin() + std::ptrdiff_t(at + 8));
    const auto body = std::span(png).subspan(at + 4, len + 4);
    EXPECT_EQ(readU32(png, at + 8 + len), std::uint32_t(::crc32(0, body.data(), uInt(body.size()))))
        << type;
    if (type == "IHDR") {
      width = int(readU32(png, at + 8));
      height = int(readU32(png, at + 12));
      EXPECT_EQ(png[at + 16], 8);  // bit depth
      EXPECT_EQ(png[at + 17], 2);  // RGB
    }
    if (type == "IDAT")
      idat.insert(idat.end(), png.begin() + std::ptrdiff_t(at + 8),
                  png.begin() + std::ptrdiff_t(at + 8 + len));
    last = type;
    at += 12 + len;
  }
  EXPECT_EQ(at, png.size());
  EXPECT_EQ(last, "IEND");
  return idat;
}

// Inflates the zlib stream (zlib checks its Adler-32) and undoes the PNG
// filters (ISO/IEC 15948 §9.2), the reverse of what the encoder does.
std::vector<std::uint8_t> decodeRows(const std::vector<std::uint8_t>& z, int width, int height,
                                     std::vector<int>& filterTypes) {
  const std::size_t rowBytes = std::size_t(width) * 3;
  std::vector<std::uint8_t> raw((rowBytes + 1) * std::size_t(height));
  uLongf rawSize = uLongf(raw.size());
  EXPECT_EQ(uncompress(raw.data(), &rawSize, z.data(), uLong(z.size())), Z_OK);
  EXPECT_EQ(rawSize, raw.size());
  std::vector<std::uint8_t> rgb(rowBytes * std::size_t(height));
  for (int y = 0; y < height; ++y) {
    const std::uint8_t* in = &raw[std::size_t(y) * (rowBytes + 1)];
    std::uint8_t* out = &rgb[std::size_t(y) * rowBytes];
    const std::uint8_t* up = y > 0 ? out - rowBytes : nullptr;
    filterTypes.push_back(in[0]);
    for (std::size_t i = 0; i < rowBytes; ++i) {
      const int a = i >= 3 ? out[i - 3] : 0, b = up ? up[i] : 0, c = up && i >= 3 ? up[i - 3] : 0;
      const int p = a + b - c, pa = std::abs(p - a), pb = std::abs(p - b), pc = std::abs(p - c);
      const int paeth = pa <= pb && pa <= pc ? a : pb <= pc ? b : c;
      const int predicted[] = {0, a, b, (a + b) / 2, paeth};
      EXPECT_LT(in[0], 5);
      out[i] = std::uint8_t(in[1 + i] + predicted[std::min<int>(in[0], 4)]);
    }
  }
  return rgb;
}

TEST(PngWriter, EncodesPixelsThatInflateAndUnfilterToTheImage) {
  constexpr int kW = 200, kH = 150;
  // Rows of three kinds, so that different filters win: noise, a gradient, a flat colour.
  std::vector<std::uint8_t> rgb(std::size_t(kW) * kH * 3);
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW * 3; ++x) {
      const std::size_t i = std::size_t(y) * kW * 3 + std::size_t(x);
      rgb[i] = y < 50    ? std::uint8_t((i * 2654435761u) >> 13)
               : y < 100 ? std::uint8_t(x + 2 * y)
                         : 77;
    }
  const auto png = encodePng(kW, kH, rgb);
  ASSERT_FALSE(png.empty());
  int w = 0, h = 0;
  const auto idat = checkedIdat(png, w, h);
  ASSERT_EQ(w, kW);
  ASSERT_EQ(h, kH);
  std::vector<int> filters;
  EXPECT_EQ(decodeRows(idat, w, h, filters), rgb);
  EXPECT_GT(std::set<int>(filters.begin(), filters.end()).size(), 1u)
      << "one filter for every kind of row";
  // The flat and gradient rows compress: well under the raw size.
  EXPECT_LT(png.size(), rgb.size() * 2 / 3);
}

TEST(PngWriter, RefusesSizesThatDisagreeWithThePixels) {
  EXPECT_TRUE(encodePng(2, 2, std::vector<std::uint8_t>(11)).empty());
  EXPECT_TRUE(encodePng(0, 2, {}).empty());
}

TEST(PreviewRenderer, DrawsFluidOverWallsAndStaysInsideTheImage) {
  const Aabb region{Vec3(0, 0, 0), Vec3(1, 1, 1)};
  PreviewRenderer r(region, Real(0.05), Real(1), 64, 48);
  const std::vector<Vec3> walls = {Vec3(0, 0, 0.5), Vec3(1, 0, 0.5)};
  const std::vector<Vec3> fluid = {Vec3(Real(0.5), Real(0.5), Real(0.5)), Vec3(100, 100, 0),
                                   Vec3(std::numeric_limits<Real>::quiet_NaN(), 0, 0)};
  const std::vector<Vec3> velocity = {Vec3(0, 0, 0), Vec3(0, 0, 0), Vec3(0, 0, 0)};
  r.drawBoundary(walls);
  r.drawFluid(fluid, velocity);
  r.drawTimeBar(0.5);
  ASSERT_EQ(r.rgb().size(), 64u * 48u * 3u);
  const auto pixel = [&](int x, int y) {
    return &r.rgb()[(std::size_t(y) * 64 + std::size_t(x)) * 3];
  };
  // The centre shows the slow (blue) particle; a corner far from everything the background.
  EXPECT_GT(pixel(32, 24)[2], pixel(32, 24)[0]);
  EXPECT_EQ(pixel(2, 2)[0], pixel(60, 2)[0]);
  EXPECT_NE(pixel(32, 24)[2], pixel(2, 2)[2]);
  EXPECT_FALSE(encodePng(r.width(), r.height(), r.rgb()).empty());
}

// The bytes of the appended array whose DataArray tag holds `tag`: its
// offset, counted from the byte after the section's '_', points at a UInt64
// byte count and the bytes (VTK XML "appended raw").
std::string appendedArray(const std::string& file, const std::string& tag) {
  const std::size_t at = file.find(tag);
  if (at == std::string::npos) return "no tag " + tag;
  const std::size_t offsetAt = file.find("offset=\"", at) + 8;
  const std::size_t offset = std::stoull(file.substr(offsetAt));
  const std::size_t data = file.find("<AppendedData encoding=\"raw\">");
  const std::size_t start = file.find('_', data) + 1 + offset;
  std::uint64_t bytes = 0;
  std::memcpy(&bytes, file.data() + start, sizeof bytes);
  return file.substr(start + sizeof bytes, bytes);
}

template <class T>
std::string bytesOf(const std::vector<T>& v) {
  return std::string(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T));
}

TEST(VtkWriter, WritesPointsVertexCellsPointAndFieldDataAppendedRaw) {
  const auto dir = tempDir("flotsam_test_vtk");
  const std::vector<Vec3> points = {Vec3(0, 0, 0), Vec3(1, 2, 3)};
  const std::vector<Real> density = {1000, 1001};
  const std::vector<Real> velocity = {0, 0, 0, 1, 1, 1};
  const std::vector<std::uint32_t> id = {7, 3};
  const VtkPointData data[] = {{"id", 1, std::span<const std::uint32_t>(id)},
                               {"velocity", 3, std::span<const Real>(velocity)},
                               {"density", 1, std::span<const Real>(density)}};
  const VtkFieldValue fields[] = {{"time", 0.25}, {"particle_radius", 0.0125}};
  const Result<void> written = writeVtuPoints(dir / "f.vtu", points, data, fields);
  ASSERT_TRUE(written) << written.error();
  const std::string file = readText(dir / "f.vtu");
  EXPECT_EQ(file.rfind("<?xml version=\"1.0\"?>", 0), 0u);
  EXPECT_NE(file.find("type=\"UnstructuredGrid\""), std::string::npos);
  EXPECT_NE(file.find("header_type=\"UInt64\""), std::string::npos);
  EXPECT_NE(file.find("NumberOfPoints=\"2\" NumberOfCells=\"2\""), std::string::npos);
  EXPECT_EQ(file.find("format=\"binary\""), std::string::npos) << "no inline base64";
  EXPECT_TRUE(file.ends_with("\n  </AppendedData>\n</VTKFile>\n"));
  // Every array reads back as the bytes handed in.
  EXPECT_EQ(appendedArray(file, "Name=\"id\""), bytesOf(id));
  EXPECT_NE(file.find("type=\"UInt32\" Name=\"id\""), std::string::npos);
  EXPECT_EQ(appendedArray(file, "Name=\"velocity\" NumberOfComponents=\"3\""), bytesOf(velocity));
  EXPECT_EQ(appendedArray(file, "Name=\"density\""), bytesOf(density));
  EXPECT_EQ(appendedArray(file, "<Points>"), bytesOf(points));
  EXPECT_EQ(appendedArray(file, "Name=\"time\" NumberOfTuples=\"1\""),
            bytesOf(std::vector<double>{0.25}));
  EXPECT_EQ(appendedArray(file, "Name=\"particle_radius\""), bytesOf(std::vector<double>{0.0125}));
  EXPECT_EQ(appendedArray(file, "Name=\"connectivity\""), bytesOf(std::vector<std::int32_t>{0, 1}));
  EXPECT_EQ(appendedArray(file, "Name=\"offsets\""), bytesOf(std::vector<std::int32_t>{1, 2}));
  EXPECT_EQ(appendedArray(file, "Name=\"types\""), std::string("\x01\x01"));  // VTK_VERTEX
  EXPECT_FALSE(std::filesystem::exists(dir / "f.vtu.tmp"));

  const VtkPointData wrong[] = {{"density", 1, std::span<const Real>(density).first(1)}};
  const Result<void> refused = writeVtuPoints(dir / "g.vtu", points, wrong);
  ASSERT_FALSE(refused);
  EXPECT_NE(refused.error().find("density"), std::string::npos);
  // No points at all is still a valid file (a scene without walls).
  const Result<void> empty = writeVtuPoints(dir / "empty.vtu", {}, {});
  EXPECT_TRUE(empty) << empty.error();
  std::filesystem::remove_all(dir);
}

TEST(PlyWriter, WritesALittleEndianPointCloudWithEveryArrayAsVertexProperties) {
  const auto dir = tempDir("flotsam_test_ply");
  const std::vector<Vec3> points = {Vec3(0, 0.5f, 0), Vec3(1, 2, 3)};
  const std::vector<std::uint32_t> id = {1, 0};
  const std::vector<Real> velocity = {0, -1, 0, 1, 1, 1};
  const std::vector<Real> density = {1000, 1001};
  const VtkPointData data[] = {{"id", 1, std::span<const std::uint32_t>(id)},
                               {"velocity", 3, std::span<const Real>(velocity)},
                               {"density", 1, std::span<const Real>(density)}};
  const VtkFieldValue fields[] = {{"time", 0.5}};
  const Result<void> written = writePlyPoints(dir / "f.ply", points, data, fields);
  ASSERT_TRUE(written) << written.error();
  const std::string file = readText(dir / "f.ply");
  const std::string real = sizeof(Real) == 4 ? "float" : "double";
  const std::string header =
      "ply\nformat binary_little_endian 1.0\ncomment flotsam\n"
      "comment time 0.5\nelement vertex 2\n"
      "property " +
      real + " x\nproperty " + real + " y\nproperty " + real + " z\nproperty uint id\nproperty " +
      real + " velocity_x\nproperty " + real + " velocity_y\nproperty " + real +
      " velocity_z\nproperty " + real + " density\nend_header\n";
  ASSERT_EQ(file.substr(0, header.size()), header);
  const std::size_t vertex = 7 * sizeof(Real) + 4;
  ASSERT_EQ(file.size(), header.size() + 2 * vertex);
  // The second vertex, field by field (this machine is little-endian, as PLY here).
  const char* v = file.data() + header.size() + vertex;
  Real x[3];
  std::uint32_t i = 0;
  Real vel[3], rho = 0;
  std::memcpy(x, v, sizeof x);
  std::memcpy(&i, v + sizeof x, 4);
  std::memcpy(vel, v + sizeof x + 4, sizeof vel);
  std::memcpy(&rho, v + sizeof x + 4 + sizeof vel, sizeof rho);
  EXPECT_EQ(x[0], 1);
  EXPECT_EQ(x[2], 3);
  EXPECT_EQ(i, 0u);
  EXPECT_EQ(vel[1], 1);
  EXPECT_EQ(rho, 1001);
  const VtkPointData wrong[] = {{"density", 1, std::span<const Real>(density).first(1)}};
  const Result<void> refused = writePlyPoints(dir / "g.ply", points, wrong, {});
  ASSERT_FALSE(refused);
  EXPECT_NE(refused.error().find("density"), std::string::npos);
  std::filesystem::remove_all(dir);
}

TEST(VtkWriter, KeepsTheCollectionValidAfterEveryFrame) {
  const auto dir = tempDir("flotsam_test_pvd");
  PvdCollection pvd;
  const Result<void> opened = pvd.open(dir / "fluid.pvd");
  ASSERT_TRUE(opened) << opened.error();
  const std::string trailer = "  </Collection>\n</VTKFile>\n";
  std::string text = readText(dir / "fluid.pvd");
  EXPECT_TRUE(text.ends_with(trailer)) << text;
  for (const auto& [time, file] : {std::pair{0.0, "fluid_00000.vtu"}, {0.02, "fluid_00001.vtu"}}) {
    const Result<void> added = pvd.add(time, file);
    ASSERT_TRUE(added) << added.error();
  }
  text = readText(dir / "fluid.pvd");
  EXPECT_TRUE(text.ends_with(trailer)) << text;
  EXPECT_NE(text.find("<DataSet timestep=\"0\" group=\"\" part=\"0\" file=\"fluid_00000.vtu\"/>"),
            std::string::npos)
      << text;
  EXPECT_NE(
      text.find("<DataSet timestep=\"0.02\" group=\"\" part=\"0\" file=\"fluid_00001.vtu\"/>"),
      std::string::npos)
      << text;
  EXPECT_EQ(text.find(trailer), text.size() - trailer.size()) << "the trailer appears once";
  pvd.close();
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace flotsam::cli
