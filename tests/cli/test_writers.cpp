// The output writers: the PNG encoder's checksums and stored deflate blocks,
// the preview renderer, the VTK files and the .pvd collection.
#include <flotsam/cli/png_writer.h>
#include <flotsam/cli/preview_renderer.h>
#include <flotsam/cli/vtk_writer.h>

#include <gtest/gtest.h>

#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace flotsam::cli {
namespace {

std::vector<std::uint8_t> bytesOf(std::string_view s) { return {s.begin(), s.end()}; }

std::uint32_t readU32(const std::vector<std::uint8_t>& b, std::size_t at) {
  return (std::uint32_t(b[at]) << 24) | (std::uint32_t(b[at + 1]) << 16) | (std::uint32_t(b[at + 2]) << 8) |
         b[at + 3];
}

std::string readText(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::filesystem::path tempDir(const char* name) {
  const auto dir = std::filesystem::temp_directory_path() / (std::string(name) + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

TEST(PngChecksums, MatchTheStandardCheckValues) {
  // The "123456789" check value of CRC-32/ISO-HDLC, and Adler-32 of "Wikipedia".
  EXPECT_EQ(crc32(bytesOf("123456789")), 0xCBF43926u);
  EXPECT_EQ(adler32(bytesOf("Wikipedia")), 0x11E60398u);
  EXPECT_EQ(adler32({}), 1u);
  // Continuing a checksum over two pieces gives the checksum of the whole.
  EXPECT_EQ(crc32(bytesOf("56789"), crc32(bytesOf("1234"))), 0xCBF43926u);
  const std::vector<std::uint8_t> big(100000, 0xFF);
  EXPECT_EQ(adler32(std::span(big).subspan(50000), adler32(std::span(big).first(50000))), adler32(big));
}

// Walks the PNG's chunks, checks every CRC, and returns the IDAT payload.
std::vector<std::uint8_t> checkedIdat(const std::vector<std::uint8_t>& png, int& width, int& height) {
  const std::uint8_t signature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
  EXPECT_EQ(std::memcmp(png.data(), signature, 8), 0);
  std::vector<std::uint8_t> idat;
  std::size_t at = 8;
  std::string last;
  while (at + 12 <= png.size()) {
    const std::uint32_t len = readU32(png, at);
    const std::string type(png.begin() + std::ptrdiff_t(at + 4), png.begin() + std::ptrdiff_t(at + 8));
    const auto body = std::span(png).subspan(at + 4, len + 4);
    EXPECT_EQ(readU32(png, at + 8 + len), crc32(body)) << type;
    if (type == "IHDR") {
      width = int(readU32(png, at + 8));
      height = int(readU32(png, at + 12));
      EXPECT_EQ(png[at + 16], 8);  // bit depth
      EXPECT_EQ(png[at + 17], 2);  // RGB
    }
    if (type == "IDAT") idat.insert(idat.end(), png.begin() + std::ptrdiff_t(at + 8), png.begin() + std::ptrdiff_t(at + 8 + len));
    last = type;
    at += 12 + len;
  }
  EXPECT_EQ(at, png.size());
  EXPECT_EQ(last, "IEND");
  return idat;
}

// Undoes the zlib stream of stored blocks, checking each header and the Adler-32.
std::vector<std::uint8_t> unstore(const std::vector<std::uint8_t>& z, int& blocks) {
  EXPECT_EQ(z[0], 0x78);
  EXPECT_EQ((z[0] * 256 + z[1]) % 31, 0);
  std::vector<std::uint8_t> out;
  std::size_t at = 2;
  blocks = 0;
  for (bool final = false; !final;) {
    final = z[at] & 1;
    EXPECT_EQ(z[at] >> 1, 0) << "not a stored block";
    const std::uint16_t len = std::uint16_t(z[at + 1] | (z[at + 2] << 8));
    const std::uint16_t nlen = std::uint16_t(z[at + 3] | (z[at + 4] << 8));
    EXPECT_EQ(std::uint16_t(~len), nlen);
    out.insert(out.end(), z.begin() + std::ptrdiff_t(at + 5), z.begin() + std::ptrdiff_t(at + 5 + len));
    at += 5 + len;
    ++blocks;
  }
  EXPECT_EQ(readU32(z, at), adler32(out));
  EXPECT_EQ(at + 4, z.size());
  return out;
}

TEST(PngWriter, EncodesPixelsInStoredBlocksWithValidChecksums) {
  constexpr int kW = 200, kH = 150;  // 150 rows of 601 bytes: two stored blocks
  std::vector<std::uint8_t> rgb(std::size_t(kW) * kH * 3);
  for (std::size_t i = 0; i < rgb.size(); ++i) rgb[i] = std::uint8_t(i * 7);
  const auto png = encodePng(kW, kH, rgb);
  ASSERT_FALSE(png.empty());
  int w = 0, h = 0, blocks = 0;
  const auto raw = unstore(checkedIdat(png, w, h), blocks);
  EXPECT_EQ(w, kW);
  EXPECT_EQ(h, kH);
  EXPECT_EQ(blocks, 2);
  ASSERT_EQ(raw.size(), std::size_t(kH) * (kW * 3 + 1));
  for (int y = 0; y < kH; ++y) {
    const std::size_t row = std::size_t(y) * (kW * 3 + 1);
    EXPECT_EQ(raw[row], 0) << "filter type of row " << y;
    EXPECT_EQ(std::memcmp(&raw[row + 1], &rgb[std::size_t(y) * kW * 3], kW * 3), 0) << "row " << y;
  }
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
  const auto pixel = [&](int x, int y) { return &r.rgb()[(std::size_t(y) * 64 + std::size_t(x)) * 3]; };
  // The centre shows the slow (blue) particle; a corner far from everything the background.
  EXPECT_GT(pixel(32, 24)[2], pixel(32, 24)[0]);
  EXPECT_EQ(pixel(2, 2)[0], pixel(60, 2)[0]);
  EXPECT_NE(pixel(32, 24)[2], pixel(2, 2)[2]);
  EXPECT_FALSE(encodePng(r.width(), r.height(), r.rgb()).empty());
}

TEST(VtkWriter, WritesPointsVertexCellsAndPointData) {
  const auto dir = tempDir("flotsam_test_vtk");
  const std::vector<Vec3> points = {Vec3(0, 0, 0), Vec3(1, 2, 3)};
  const std::vector<Real> density = {1000, 1001};
  const std::vector<Real> velocity = {0, 0, 0, 1, 1, 1};
  const VtkPointData data[] = {{"velocity", 3, velocity}, {"density", 1, density}};
  std::string error;
  ASSERT_TRUE(writeVtuPoints(dir / "f.vtu", points, data, error)) << error;
  const std::string xml = readText(dir / "f.vtu");
  EXPECT_EQ(xml.rfind("<?xml version=\"1.0\"?>", 0), 0u);
  EXPECT_NE(xml.find("type=\"UnstructuredGrid\""), std::string::npos);
  EXPECT_NE(xml.find("header_type=\"UInt64\""), std::string::npos);
  EXPECT_NE(xml.find("NumberOfPoints=\"2\" NumberOfCells=\"2\""), std::string::npos);
  EXPECT_NE(xml.find("Name=\"velocity\" NumberOfComponents=\"3\" format=\"binary\""), std::string::npos);
  EXPECT_NE(xml.find("Name=\"density\""), std::string::npos);
  EXPECT_NE(xml.find("Name=\"types\""), std::string::npos);
  EXPECT_NE(xml.find("</VTKFile>"), std::string::npos);
  // The types array: base64 of the 8-byte count 2 and two bytes of VTK_VERTEX (1).
  EXPECT_NE(xml.find("AgAAAAAAAAABAQ=="), std::string::npos);
  EXPECT_FALSE(std::filesystem::exists(dir / "f.vtu.tmp"));

  const VtkPointData wrong[] = {{"density", 1, std::span<const Real>(density).first(1)}};
  EXPECT_FALSE(writeVtuPoints(dir / "g.vtu", points, wrong, error));
  EXPECT_NE(error.find("density"), std::string::npos);
  // No points at all is still a valid file (a scene without walls).
  EXPECT_TRUE(writeVtuPoints(dir / "empty.vtu", {}, {}, error)) << error;
  std::filesystem::remove_all(dir);
}

TEST(VtkWriter, KeepsTheCollectionValidAfterEveryFrame) {
  const auto dir = tempDir("flotsam_test_pvd");
  PvdCollection pvd;
  std::string error;
  ASSERT_TRUE(pvd.open(dir / "fluid.pvd", error)) << error;
  const std::string trailer = "  </Collection>\n</VTKFile>\n";
  std::string text = readText(dir / "fluid.pvd");
  EXPECT_TRUE(text.ends_with(trailer)) << text;
  ASSERT_TRUE(pvd.add(0, "fluid_00000.vtu", error)) << error;
  ASSERT_TRUE(pvd.add(0.02, "fluid_00001.vtu", error)) << error;
  text = readText(dir / "fluid.pvd");
  EXPECT_TRUE(text.ends_with(trailer)) << text;
  EXPECT_NE(text.find("<DataSet timestep=\"0\" group=\"\" part=\"0\" file=\"fluid_00000.vtu\"/>"), std::string::npos) << text;
  EXPECT_NE(text.find("<DataSet timestep=\"0.02\" group=\"\" part=\"0\" file=\"fluid_00001.vtu\"/>"), std::string::npos) << text;
  EXPECT_EQ(text.find(trailer), text.size() - trailer.size()) << "the trailer appears once";
  pvd.close();
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace flotsam::cli
