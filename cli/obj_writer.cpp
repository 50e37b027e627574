// Wavefront OBJ: one object per mesh, vertex and normal indices counted
// from 1 across the whole file.
#include <flotsam/cli/surface_mesh.h>

#include "output_files.h"

#include <algorithm>
#include <cstdio>

namespace flotsam::cli {

bool writeObj(const std::filesystem::path& path, std::span<const NamedMesh> meshes,
              std::string& error) {
  std::string text = "# flotsam\n";
  std::uint64_t first = 1;
  // Six significant digits: a micrometre on a metre-sized scene, a
  // five-thousandth of the finest radius the README tests (5 mm), in two
  // thirds of the bytes of the shortest exact form of a float; unit normals
  // to four.
  const auto vec = [&text](const char* tag, const Vec3& v, int digits) {
    char buf[96];
    const int n = std::snprintf(buf, sizeof buf, "%s %.*g %.*g %.*g\n", tag, digits, double(v.x()),
                                digits, double(v.y()), digits, double(v.z()));
    text.append(buf, std::size_t(std::max(0, std::min(n, int(sizeof buf) - 1))));
  };
  for (const NamedMesh& m : meshes) {
    if (!m.mesh) continue;
    const TriangleMesh& mesh = *m.mesh;
    // Object names end at the line; keep them on it.
    std::string name = m.name;
    for (char& c : name)
      if (c == '\n' || c == '\r') c = ' ';
    text += "o " + name + "\n";
    for (const Vec3& v : mesh.vertices) vec("v", v, 6);
    for (const Vec3& n : mesh.normals) vec("vn", n, 4);
    const bool normals = mesh.normals.size() == mesh.vertices.size();
    for (const auto& t : mesh.triangles) {
      text += 'f';
      for (std::uint32_t i : t) {
        const std::string index = std::to_string(first + i);
        text += ' ' + index;
        if (normals) text += "//" + index;
      }
      text += '\n';
    }
    first += mesh.vertices.size();
  }
  return writeFileAtomically(path, text, error);
}

}  // namespace flotsam::cli
