// Writes the seed corpus of fuzz_mesh: the shipped meshes and the files of
// tests/coupling/broken_meshes.h, each as fuzz_mesh reads its input (one byte
// for the extension, then the file).
//   make_mesh_corpus ASSETS_MESH_DIR OUT_DIR
#include "broken_meshes.h"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace {

namespace fs = std::filesystem;

// The order of fuzz_mesh.cpp's kExtensions.
char extensionByte(const std::string& ext) {
  const char* all[] = {"obj", "stl", "ply", "gltf", "glb"};
  for (int i = 0; i < 5; ++i)
    if (ext == all[i]) return char(i);
  return 0;
}

void put(const fs::path& dir, const std::string& name, const std::string& ext,
         const std::string& bytes) {
  std::ofstream(dir / (name + "." + ext), std::ios::binary) << extensionByte(ext) << bytes;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: make_mesh_corpus ASSETS_MESH_DIR OUT_DIR\n");
    return 2;
  }
  const fs::path assets = argv[1], out = argv[2];
  fs::create_directories(out);
  for (const auto& entry : fs::directory_iterator(assets)) {
    const std::string ext =
        entry.path().extension().string().substr(entry.path().extension().empty() ? 0 : 1);
    if (ext == "cpp" || entry.file_size() > 32 * 1024) continue;
    std::ifstream in(entry.path(), std::ios::binary);
    std::ostringstream s;
    s << in.rdbuf();
    put(out, "assets_" + entry.path().stem().string(), ext, s.str());
  }
  using flotsam::test::PlyFormat;
  constexpr std::int64_t kLie = 0x7ffffff0;
  put(out, "tet", "glb", flotsam::test::glbFile());
  put(out, "lie_json_chunk", "glb", flotsam::test::glbFile({.jsonLength = kLie}));
  put(out, "lie_bin_chunk", "glb", flotsam::test::glbFile({.binLength = kLie}));
  put(out, "lie_total", "glb", flotsam::test::glbFile({.totalLength = kLie}));
  put(out, "tet_ascii", "ply", flotsam::test::plyFile(PlyFormat::Ascii));
  put(out, "tet_le", "ply", flotsam::test::plyFile(PlyFormat::BinaryLittle));
  put(out, "tet_be", "ply", flotsam::test::plyFile(PlyFormat::BinaryBig));
  put(out, "lie_vertices_le", "ply",
      flotsam::test::plyFile(PlyFormat::BinaryLittle, {.vertexCount = 2000000000}));
  put(out, "lie_vertices_ascii", "ply",
      flotsam::test::plyFile(PlyFormat::Ascii, {.vertexCount = 2000000000}));
  put(out, "lie_list_le", "ply",
      flotsam::test::plyFile(PlyFormat::BinaryLittle, {.firstListLength = 2000000000}));
  put(out, "lie_list_ascii", "ply",
      flotsam::test::plyFile(PlyFormat::Ascii, {.firstListLength = 2000000000}));
  put(out, "tet", "stl", flotsam::test::stlFile());
  put(out, "lie_count", "stl", flotsam::test::stlFile(100000000));
  for (const auto& m : flotsam::test::degenerateMeshes())
    put(out, "degenerate_" + m.name, "obj", m.bytes);
  return 0;
}
