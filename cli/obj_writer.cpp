// Wavefront OBJ: one object per mesh, vertex and normal indices counted
// from 1 across the whole file.
#include <flotsam/cli/surface_mesh.h>

#include "number_format.h"
#include "output_files.h"

namespace flotsam::cli {

bool writeObj(const std::filesystem::path& path, std::span<const NamedMesh> meshes,
              std::string& error) {
  std::string text = "# flotsam\n";
  std::uint64_t first = 1;
  const auto vec = [&text](const char* tag, const Vec3& v) {
    text += tag;
    for (int c = 0; c < 3; ++c) {
      text += ' ';
      appendNumber(text, double(v[c]));
    }
    text += '\n';
  };
  for (const NamedMesh& m : meshes) {
    if (!m.mesh) continue;
    const TriangleMesh& mesh = *m.mesh;
    // Object names end at the line; keep them on it.
    std::string name = m.name;
    for (char& c : name)
      if (c == '\n' || c == '\r') c = ' ';
    text += "o " + name + "\n";
    for (const Vec3& v : mesh.vertices) vec("v", v);
    for (const Vec3& n : mesh.normals) vec("vn", n);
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
