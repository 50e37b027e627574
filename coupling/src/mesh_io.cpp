// Mesh files through assimp: the only file that includes assimp.
#include <flotsam/coupling/mesh.h>

#include "isolated_call.h"
#include "mesh_container.h"

#include <assimp/DefaultIOSystem.h>
#include <assimp/config.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <assimp/Importer.hpp>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <exception>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>
#include <sstream>
#include <utility>

namespace flotsam::coupling {

namespace {

using Mat4d = Eigen::Matrix4d;

Mat4d fromAssimp(const aiMatrix4x4& m) {
  Mat4d out;
  out << m.a1, m.a2, m.a3, m.a4, m.b1, m.b2, m.b3, m.b4, m.c1, m.c2, m.c3, m.c4, m.d1, m.d2, m.d3,
      m.d4;
  return out;
}

// A node hierarchy this deep is a malformed or hostile file, not a model.
constexpr std::size_t kMaxNodeDepth = 1024;

// Appends the triangles of every mesh the node tree references, each with
// its node's accumulated transform. An error on a malformed tree.
Result<void> collect(const aiScene& scene, const Eigen::Vector3d& scale, TriangleMesh& out) {
  struct Item {
    const aiNode* node;
    Mat4d transform;
    std::size_t depth;
  };
  std::vector<Item> stack;
  stack.push_back({scene.mRootNode, fromAssimp(scene.mRootNode->mTransformation), 0});
  const double scaleSign = scale.prod() < 0 ? -1 : 1;
  while (!stack.empty()) {
    const Item item = stack.back();
    stack.pop_back();
    if (item.depth > kMaxNodeDepth) return fail("the node hierarchy is deeper than 1024 levels");
    const Eigen::Matrix3d linear = item.transform.topLeftCorner<3, 3>();
    // A mirroring transform turns counter-clockwise into clockwise.
    const bool flip = linear.determinant() * scaleSign < 0;
    for (unsigned m = 0; m < item.node->mNumMeshes; ++m) {
      const unsigned index = item.node->mMeshes[m];
      if (index >= scene.mNumMeshes || !scene.mMeshes[index]) continue;
      const aiMesh& mesh = *scene.mMeshes[index];
      if (!(mesh.mPrimitiveTypes & aiPrimitiveType_TRIANGLE) || !mesh.mVertices) continue;
      const std::uint32_t base = std::uint32_t(out.vertices.size());
      for (unsigned v = 0; v < mesh.mNumVertices; ++v) {
        const aiVector3D& p = mesh.mVertices[v];
        const Eigen::Vector4d h = item.transform * Eigen::Vector4d(p.x, p.y, p.z, 1);
        out.vertices.push_back(h.head<3>().cwiseProduct(scale).cast<Real>());
      }
      for (unsigned f = 0; f < mesh.mNumFaces; ++f) {
        const aiFace& face = mesh.mFaces[f];
        if (face.mNumIndices != 3 || !face.mIndices) continue;
        const unsigned* i = face.mIndices;
        if (i[0] >= mesh.mNumVertices || i[1] >= mesh.mNumVertices || i[2] >= mesh.mNumVertices)
          continue;
        if (flip)
          out.triangles.push_back({base + i[0], base + i[2], base + i[1]});
        else
          out.triangles.push_back({base + i[0], base + i[1], base + i[2]});
      }
    }
    // Children pushed in reverse so that they are visited in file order
    // (the merged vertex order, hence the welding, follows the file).
    for (unsigned c = item.node->mNumChildren; c-- > 0;) {
      const aiNode* child = item.node->mChildren[c];
      if (child)
        stack.push_back(
            {child, item.transform * fromAssimp(child->mTransformation), item.depth + 1});
    }
  }
  return {};
}

// Sets each mesh's primitive types to those of its faces; false for a face
// without corners. assimp 5.2's PLY reader can declare polygons a mesh does
// not have (faces of no corners among them), and its Triangulate step then
// fails an assertion and aborts the process (found by fuzz_mesh).
bool recountPrimitiveTypes(const aiScene& scene) {
  for (unsigned m = 0; m < scene.mNumMeshes; ++m) {
    aiMesh* mesh = scene.mMeshes[m];
    if (!mesh || !mesh->mFaces) continue;
    unsigned types = 0;
    for (unsigned f = 0; f < mesh->mNumFaces; ++f) {
      const unsigned n = mesh->mFaces[f].mNumIndices;
      if (n == 0 || !mesh->mFaces[f].mIndices) return false;
      types |= n == 1   ? aiPrimitiveType_POINT
               : n == 2 ? aiPrimitiveType_LINE
               : n == 3 ? aiPrimitiveType_TRIANGLE
                        : aiPrimitiveType_POLYGON;
    }
    mesh->mPrimitiveTypes = types;
  }
  return true;
}

// Why a file may not be read, or empty: only regular files of at most
// kMaxMeshFileBytes. Opening a FIFO blocks until someone writes to it, and a
// device (/dev/zero) never ends.
std::string refusal(const std::string& path) {
  std::error_code ec;
  const auto status = std::filesystem::status(path, ec);
  if (ec || !std::filesystem::exists(status)) return "no such file";
  if (std::filesystem::is_directory(status)) return "is a folder, not a mesh file";
  if (!std::filesystem::is_regular_file(status))
    return "is not a regular file (a pipe or a device)";
  const std::uintmax_t size = std::filesystem::file_size(path, ec);
  if (ec) return "cannot tell the file's size: " + ec.message();
  if (size > kMaxMeshFileBytes)
    return "the file holds " + std::to_string(size) + " bytes, more than the " +
           std::to_string(kMaxMeshFileBytes >> 20) + " MiB a body's mesh may have";
  return {};
}

// assimp's file access with the same rule for every file it opens: the mesh
// and what it refers to (a glTF's buffers and images, an OBJ's materials).
// The first refusal is kept for the message.
class GuardedIOSystem : public Assimp::DefaultIOSystem {
 public:
  bool Exists(const char* file) const override { return refusal(file).empty(); }
  Assimp::IOStream* Open(const char* file, const char* mode) override {
    const std::string why = refusal(file);
    if (!why.empty()) {
      if (m_refused.empty()) m_refused = std::string(file) + ": " + why;
      return nullptr;
    }
    return Assimp::DefaultIOSystem::Open(file, mode);
  }
  [[nodiscard]] const std::string& refused() const { return m_refused; }

 private:
  std::string m_refused;
};

// The part that runs assimp, in the child process of loadMesh: the file's
// triangles into `mesh`, or the problem.
std::string readWithAssimp(const std::string& path, const Vec3& scale, TriangleMesh& mesh) {
  Assimp::Importer importer;
  auto guard = std::make_unique<GuardedIOSystem>();
  const GuardedIOSystem* io = guard.get();
  importer.SetIOHandler(guard.release());  // the importer deletes it
  // Points and lines carry no volume or surface: SortByPType splits them
  // into meshes of their own and this drops those meshes.
  importer.SetPropertyInteger(AI_CONFIG_PP_SBP_REMOVE,
                              aiPrimitiveType_POINT | aiPrimitiveType_LINE);
  // Not aiProcess_FindDegenerates: in assimp 5.2 it also drops triangles
  // under an absolute area of 1e-6 (file units²), holes in a fine mesh in
  // metres; weldVertices drops the truly degenerate ones instead.
  // Read and validated first, post-processed after: the primitive types
  // a reader declares are redone from the faces in between (see
  // recountPrimitiveTypes).
  const auto assimpFailed = [&] {
    // assimp quotes names from the file, which may be any bytes: keep the
    // message one printable line.
    std::string why = importer.GetErrorString();
    for (char& c : why)
      if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) c = '?';
    if (!io->refused().empty()) why += " (refused to open " + io->refused() + ")";
    return "assimp cannot read it: " + why;
  };
  const aiScene* scene = importer.ReadFile(path, aiProcess_ValidateDataStructure);
  if (!scene) return assimpFailed();
  if (!recountPrimitiveTypes(*scene)) return "the file has a face without corners";
  scene = importer.ApplyPostProcessing(aiProcess_Triangulate | aiProcess_JoinIdenticalVertices |
                                       aiProcess_SortByPType);
  if (!scene) return assimpFailed();
  if (!scene->mRootNode) return "the file has no node hierarchy (no geometry)";
  const Result<void> collected = collect(*scene, scale.cast<double>(), mesh);
  return collected ? std::string() : collected.error();
}

// The child's answer: vertex and triangle counts, then both arrays.
static_assert(sizeof(Vec3) == 3 * sizeof(Real), "a vertex is three packed scalars");
std::string serialise(const TriangleMesh& mesh) {
  const std::uint64_t counts[2] = {mesh.vertices.size(), mesh.triangles.size()};
  std::string out(sizeof counts + mesh.vertices.size() * sizeof(Vec3) +
                      mesh.triangles.size() * sizeof(mesh.triangles[0]),
                  '\0');
  char* at = out.data();
  std::memcpy(at, counts, sizeof counts);
  at += sizeof counts;
  if (!mesh.vertices.empty())
    std::memcpy(at, mesh.vertices.data()->data(), mesh.vertices.size() * sizeof(Vec3));
  at += mesh.vertices.size() * sizeof(Vec3);
  if (!mesh.triangles.empty())
    std::memcpy(at, mesh.triangles.data(), mesh.triangles.size() * sizeof(mesh.triangles[0]));
  return out;
}

bool deserialise(const std::string& in, TriangleMesh& mesh) {
  std::uint64_t counts[2];
  if (in.size() < sizeof counts) return false;
  std::memcpy(counts, in.data(), sizeof counts);
  const std::size_t payload = in.size() - sizeof counts;
  if (counts[0] > payload / sizeof(Vec3) || counts[1] > payload / sizeof(mesh.triangles[0]) ||
      counts[0] * sizeof(Vec3) + counts[1] * sizeof(mesh.triangles[0]) != payload)
    return false;
  mesh.vertices.resize(std::size_t(counts[0]));
  mesh.triangles.resize(std::size_t(counts[1]));
  const char* at = in.data() + sizeof counts;
  if (counts[0]) std::memcpy(mesh.vertices.data()->data(), at, mesh.vertices.size() * sizeof(Vec3));
  at += mesh.vertices.size() * sizeof(Vec3);
  if (counts[1])
    std::memcpy(mesh.triangles.data(), at, mesh.triangles.size() * sizeof(mesh.triangles[0]));
  return true;
}

}  // namespace

Result<TriangleMesh> loadMesh(const std::string& path, const Vec3& scale) {
  const auto refuse = [&](const std::string& message) { return fail(path + ": " + message); };
  {
    std::ostringstream bad;
    for (int axis = 0; axis < 3; ++axis)
      if (!std::isfinite(scale[axis]) || scale[axis] == 0) {
        if (bad.tellp() > 0) bad << "; ";
        bad << "scale[" << axis << "] = " << scale[axis] << ": must be finite and non-zero";
      }
    if (bad.tellp() > 0) return refuse(bad.str());
  }
  if (const std::string why = refusal(path); !why.empty()) return refuse(why);
  std::error_code ec;
  const std::uintmax_t fileSize = std::filesystem::file_size(path, ec);
  if (ec) return refuse("cannot tell the file's size: " + ec.message());
  {
    // The sizes the container declares are checked before assimp believes them.
    std::ifstream in(path, std::ios::binary);
    if (!in) return refuse(std::string("cannot open the file: ") + std::strerror(errno));
    std::string bytes(std::size_t(fileSize), '\0');
    if (!in.read(bytes.data(), std::streamsize(fileSize)))
      return refuse(std::string("cannot read the file: ") + std::strerror(errno));
    const std::string problem = checkMeshContainer(bytes);
    if (!problem.empty()) return refuse(problem);
  }

  // assimp runs in a child process: its importers are not hardened against
  // hostile files and a stray write of theirs must not reach this process.
  // Allowed time: 5 s, and 2 s more per MiB of file. assimp reads a MiB in
  // tens of milliseconds (a few hundred under the sanitizers); a malformed
  // PLY header of 680 bytes that it never finishes reading cost 30 s.
  IsolationLimits limits;
  limits.seconds = 5 + 2 * double(fileSize) / double(1 << 20);
  const IsolatedResult read = runIsolated(
      [&](std::string& answer) {
        TriangleMesh found;
        try {
          answer = readWithAssimp(path, scale, found);
        } catch (const std::exception& e) {
          answer = std::string("assimp failed while reading it: ") + e.what();
        } catch (...) {
          answer = "assimp failed while reading it";
        }
        if (!answer.empty()) return false;
        answer = serialise(found);
        return true;
      },
      limits);
  if (!read.problem.empty()) return refuse("assimp " + read.problem + " while reading it");
  if (!read.ok) return refuse(read.answer);
  TriangleMesh mesh;
  if (!deserialise(read.answer, mesh))
    return refuse("the reading process answered with a malformed mesh");

  for (const Vec3& v : mesh.vertices)
    if (!v.allFinite()) return refuse("a vertex is not finite after the node transforms and scale");
  if (mesh.triangles.empty())
    return refuse("the file holds no triangles (points and lines are ignored)");
  // The diagonal in double: in float its square overflows from 1.8e19 m on,
  // and an infinite tolerance would weld every vertex into one.
  const Aabb box = bounds(mesh);
  const double diagonal = (box.hi - box.lo).cast<double>().norm();
  if (!(diagonal * 1e-6 < double(std::numeric_limits<Real>::max())))
    return refuse("the mesh spans " + std::to_string(diagonal) +
                  " m, beyond what the core's numbers hold");
  weldVertices(mesh, Real(1e-6 * diagonal));
  if (mesh.triangles.empty())
    return refuse("every triangle of the file is degenerate (a repeated corner)");
  return mesh;
}

}  // namespace flotsam::coupling
