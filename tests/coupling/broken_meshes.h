#pragma once
// Mesh files written byte by byte for the loading tests and the fuzz corpus:
// one closed tetrahedron in each container format, honest, and with each
// size its container declares made to lie; and OBJ files of degenerate
// geometry. Written here, not read from assets, so that each lie is exact.
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

namespace flotsam::test {

/// A closed tetrahedron with outward faces: the geometry every file holds.
struct Tetrahedron {
  std::vector<std::array<float, 3>> vertices{{0, 0, 0}, {0.1f, 0, 0}, {0, 0.1f, 0}, {0, 0, 0.1f}};
  std::vector<std::array<std::uint32_t, 3>> faces{{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
};

inline void putU32(std::string& s, std::uint32_t v) {
  for (int k = 0; k < 4; ++k) s += char((v >> (8 * k)) & 0xff);
}
inline void putU32be(std::string& s, std::uint32_t v) {
  for (int k = 3; k >= 0; --k) s += char((v >> (8 * k)) & 0xff);
}
inline void putF32(std::string& s, float f, bool bigEndian = false) {
  std::uint32_t v;
  std::memcpy(&v, &f, 4);
  bigEndian ? putU32be(s, v) : putU32(s, v);
}

/// What a GLB's header and chunks declare; unset fields tell the truth.
struct GlbLies {
  std::int64_t totalLength = -1;
  std::int64_t jsonLength = -1;
  std::int64_t binLength = -1;
};

/// A binary glTF 2 file of the tetrahedron (positions and 16-bit indices in its BIN chunk).
inline std::string glbFile(const GlbLies& lies = {}) {
  const Tetrahedron t;
  std::string bin;
  for (const auto& v : t.vertices)
    for (float c : v) putF32(bin, c);
  for (const auto& f : t.faces)
    for (std::uint32_t i : f) bin += char(i), bin += char(0);
  while (bin.size() % 4) bin += '\0';
  std::string json =
      R"({"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":[0]}],"nodes":[{"mesh":0}],)"
      R"("meshes":[{"primitives":[{"attributes":{"POSITION":0},"indices":1,"mode":4}]}],)"
      R"("accessors":[{"bufferView":0,"componentType":5126,"count":4,"type":"VEC3",)"
      R"("min":[0,0,0],"max":[0.1,0.1,0.1]},{"bufferView":1,"componentType":5123,"count":12,"type":"SCALAR"}],)"
      R"("bufferViews":[{"buffer":0,"byteOffset":0,"byteLength":48},{"buffer":0,"byteOffset":48,"byteLength":24}],)"
      R"("buffers":[{"byteLength":72}]})";
  while (json.size() % 4) json += ' ';
  std::string body;
  putU32(body, lies.jsonLength >= 0 ? std::uint32_t(lies.jsonLength) : std::uint32_t(json.size()));
  putU32(body, 0x4E4F534Au);  // "JSON"
  body += json;
  putU32(body, lies.binLength >= 0 ? std::uint32_t(lies.binLength) : std::uint32_t(bin.size()));
  putU32(body, 0x004E4942u);  // "BIN\0"
  body += bin;
  std::string out = "glTF";
  putU32(out, 2);
  putU32(out,
         lies.totalLength >= 0 ? std::uint32_t(lies.totalLength) : std::uint32_t(12 + body.size()));
  return out + body;
}

/// What a PLY's header declares; unset fields tell the truth.
struct PlyLies {
  std::int64_t vertexCount = -1;
  std::int64_t faceCount = -1;
  std::int64_t firstListLength = -1;  ///< the first face's index count
};

enum class PlyFormat { Ascii, BinaryLittle, BinaryBig };

/// A PLY file of the tetrahedron: float x y z, faces as `list uchar int`
/// (`list uint int` when the first list lies, so that the lie fits).
inline std::string plyFile(PlyFormat format, const PlyLies& lies = {}) {
  const Tetrahedron t;
  const bool wideCount = lies.firstListLength >= 0;
  std::string s = "ply\nformat ";
  s += format == PlyFormat::Ascii          ? "ascii"
       : format == PlyFormat::BinaryLittle ? "binary_little_endian"
                                           : "binary_big_endian";
  s += " 1.0\ncomment written by tests/coupling/broken_meshes.h\n";
  s += "element vertex " + std::to_string(lies.vertexCount >= 0 ? lies.vertexCount : 4) + "\n";
  s += "property float x\nproperty float y\nproperty float z\n";
  s += "element face " + std::to_string(lies.faceCount >= 0 ? lies.faceCount : 4) + "\n";
  s += wideCount ? "property list uint int vertex_indices\n"
                 : "property list uchar int vertex_indices\n";
  s += "end_header\n";
  const bool big = format == PlyFormat::BinaryBig;
  for (const auto& v : t.vertices) {
    if (format == PlyFormat::Ascii) {
      s += std::to_string(v[0]) + " " + std::to_string(v[1]) + " " + std::to_string(v[2]) + "\n";
    } else {
      for (float c : v) putF32(s, c, big);
    }
  }
  bool first = true;
  for (const auto& f : t.faces) {
    const std::uint32_t n = first && wideCount ? std::uint32_t(lies.firstListLength) : 3;
    first = false;
    if (format == PlyFormat::Ascii) {
      s += std::to_string(n) + " " + std::to_string(f[0]) + " " + std::to_string(f[1]) + " " +
           std::to_string(f[2]) + "\n";
      continue;
    }
    if (wideCount)
      big ? putU32be(s, n) : putU32(s, n);
    else
      s += char(n);
    for (std::uint32_t i : f) big ? putU32be(s, i) : putU32(s, i);
  }
  return s;
}

/// A binary STL of the tetrahedron; `declared` triangles in its header (the truth when < 0).
inline std::string stlFile(std::int64_t declared = -1) {
  const Tetrahedron t;
  std::string s(80, ' ');
  putU32(s, declared >= 0 ? std::uint32_t(declared) : std::uint32_t(t.faces.size()));
  for (const auto& f : t.faces) {
    for (int k = 0; k < 3; ++k) putF32(s, 0);  // normal: assimp recomputes none; zero is allowed
    for (std::uint32_t i : f)
      for (float c : t.vertices[i]) putF32(s, c);
    s += std::string(2, '\0');
  }
  return s;
}

/// An OBJ file of the tetrahedron's faces over `vertices` (4 of them, any values).
inline std::string objFile(const std::vector<std::array<double, 3>>& vertices,
                           const std::string& extraLines = "") {
  const Tetrahedron t;
  std::string s;
  char line[160];
  for (const auto& v : vertices) {
    std::snprintf(line, sizeof line, "v %.9g %.9g %.9g\n", v[0], v[1], v[2]);
    s += line;
  }
  for (const auto& f : t.faces)
    s += "f " + std::to_string(f[0] + 1) + " " + std::to_string(f[1] + 1) + " " +
         std::to_string(f[2] + 1) + "\n";
  return s + extraLines;
}

/// The tetrahedron's corners scaled by `s` and moved by `offset`.
inline std::vector<std::array<double, 3>> tetCorners(double s, double offset = 0) {
  const Tetrahedron t;
  std::vector<std::array<double, 3>> out;
  for (const auto& v : t.vertices)
    out.push_back({v[0] * s + offset, v[1] * s + offset, v[2] * s + offset});
  return out;
}

/// A named degenerate OBJ file.
struct DegenerateMesh {
  std::string name;
  std::string bytes;
};

/// OBJ files of degenerate geometry: non-finite, collapsed, tiny, huge,
/// far away, non-manifold, with bad indices. Each must load or be refused,
/// never crash or hang, through every path that reads a mesh.
inline std::vector<DegenerateMesh> degenerateMeshes() {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  auto corners = tetCorners(1);
  std::vector<DegenerateMesh> out;
  auto with = [&](std::size_t i, std::array<double, 3> v) {
    auto c = corners;
    c[i] = v;
    return c;
  };
  out.push_back({"nan_vertex", objFile(with(0, {nan, 0, 0}))});
  out.push_back({"inf_vertex", objFile(with(1, {inf, 0, 0}))});
  out.push_back({"collinear", objFile({{0, 0, 0}, {0.1, 0, 0}, {0.2, 0, 0}, {0.3, 0, 0}})});
  out.push_back(
      {"one_point", objFile({{0.1, 0.1, 0.1}, {0.1, 0.1, 0.1}, {0.1, 0.1, 0.1}, {0.1, 0.1, 0.1}})});
  out.push_back({"one_nanometre", objFile(tetCorners(1e-8))});
  out.push_back({"far_away", objFile(tetCorners(1, 1e30))});
  out.push_back({"huge", objFile(tetCorners(1e31))});
  out.push_back(
      {"float_overflow", objFile({{-3e38, 0, 0}, {3e38, 0, 0}, {0, 3e38, 0}, {0, 0, 3e38}})});
  out.push_back({"non_manifold", objFile(tetCorners(1), "v 0.05 -0.05 0.05\nf 1 2 5\n")});
  out.push_back({"open", objFile(tetCorners(1)).substr(0, objFile(tetCorners(1)).rfind("f "))});
  out.push_back({"bad_indices", objFile(tetCorners(1), "f 1 2 999999999\nf -7 -8 -9\nf 0 0 0\n")});
  return out;
}

}  // namespace flotsam::test
