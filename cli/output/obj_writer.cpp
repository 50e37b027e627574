// Wavefront OBJ: one object per mesh, vertex and normal indices counted
// from 1 across the whole file.
#include <flotsam/cli/surface_mesh.h>

#include "output/number_format.h"
#include "output/output_files.h"

#include <algorithm>
#include <cstdio>

namespace flotsam::cli {

Result<void> writeObj(const std::filesystem::path& path, std::span<const NamedMesh> meshes) {
  std::string text = "# flotsam\n";
  std::uint64_t first = 1, firstNormal = 1;  // vertex and normal indices count apart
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
    const bool flat = !mesh.triangles.empty() && mesh.faceNormals.size() == mesh.triangles.size();
    const bool normals = !flat && mesh.normals.size() == mesh.vertices.size();
    for (const Vec3& v : mesh.vertices) vec("v", v, 6);
    for (const Vec3& n : flat ? mesh.faceNormals : mesh.normals) vec("vn", n, 4);
    for (std::size_t k = 0; k < mesh.triangles.size(); ++k) {
      text += 'f';
      for (std::uint32_t i : mesh.triangles[k]) {
        text += ' ' + std::to_string(first + i);
        if (normals) text += "//" + std::to_string(first + i);
        if (flat) text += "//" + std::to_string(firstNormal + k);
      }
      text += '\n';
    }
    first += mesh.vertices.size();
    firstNormal += flat ? mesh.faceNormals.size() : mesh.normals.size();
  }
  return writeFileAtomically(path, text);
}

Result<void> writeFileSeries(const std::filesystem::path& path, std::span<const SeriesFile> files) {
  std::string text = "{\n  \"file-series-version\": \"1.0\",\n  \"files\": [";
  for (std::size_t i = 0; i < files.size(); ++i) {
    text += i == 0 ? "\n    {\"name\": \"" : ",\n    {\"name\": \"";
    for (const char c : files[i].name) {
      if (c == '"' || c == '\\') text += '\\';
      if (static_cast<unsigned char>(c) >= 0x20) text += c;
    }
    text += "\", \"time\": ";
    appendNumber(text, files[i].time);
    text += '}';
  }
  text += files.empty() ? "]\n}\n" : "\n  ]\n}\n";
  return writeFileAtomically(path, text);
}

}  // namespace flotsam::cli
