// The `bodies` list of a scene file: names, shapes, mass properties, pose,
// velocities and contact settings, each checked on its own.

#include "scene/scene_reader.h"

#include "scene/scene_keys.h"
#include "scene/scene_limits.h"

#include <array>
#include <cmath>
#include <fstream>
#include <map>
#include <numbers>

namespace flotsam::cli {

namespace {

namespace fs = std::filesystem;

struct ShapeInfo {
  std::string_view name;
  ShapeType type;
  std::array<std::string_view, 2> keys;  ///< the keys this shape takes (empty: unused slot)
};

constexpr std::array<ShapeInfo, 6> kShapes = {{
    {"box", ShapeType::Box, {"half_extents", ""}},
    {"sphere", ShapeType::Sphere, {"radius", ""}},
    {"capsule", ShapeType::Capsule, {"radius", "height"}},
    {"cylinder", ShapeType::Cylinder, {"radius", "height"}},
    {"convex", ShapeType::Convex, {"file", "scale"}},
    {"mesh", ShapeType::Mesh, {"file", "scale"}},
}};

std::string takesText(const ShapeInfo& info) {
  std::string out = "a " + std::string(info.name) + " takes " + std::string(info.keys[0]);
  if (!info.keys[1].empty()) out += " and " + std::string(info.keys[1]);
  return out;
}

// Checks each component of a vector read at `path` is > 0 (unit `unit`).
bool allPositive(const SceneVec& v, const std::string& path, std::string_view unit,
                 Diagnostics& diag) {
  bool ok = true;
  for (std::size_t i = 0; i < 3; ++i)
    if (!(v[Eigen::Index(i)] > 0)) {
      std::string problem = "must be > 0";
      if (!unit.empty()) {
        problem += ' ';
        problem += unit;
      }
      diag.error(indexPath(path, i), problem + ", got " + numberText(v[Eigen::Index(i)]));
      ok = false;
    }
  return ok;
}

void readMeshFile(const ObjectReader& r, const fs::path& baseDir, ShapeSettings& shape) {
  const auto file = r.string("file", /*required=*/true);
  if (!file) return;
  if (file->empty()) {
    r.diag().error(r.pathOf("file"), "must name a mesh file, got \"\"");
    return;
  }
  const fs::path given(*file);
  const fs::path resolved = given.is_absolute() ? given : baseDir / given;
  const auto fail = [&](const std::string& why) {
    r.diag().error(r.pathOf("file"), "cannot read the mesh file " + quoteText(*file) +
                                         " (looked for " + quoteText(resolved.string()) +
                                         "): " + why);
  };
  std::error_code ec;
  const auto status = fs::status(resolved, ec);
  if (!fs::exists(status)) return fail(missingFileProblem(resolved));
  if (fs::is_directory(status)) return fail("it is a folder");
  // A FIFO or a device would block the open or never end: only regular files.
  if (!fs::is_regular_file(status)) return fail("it is not a regular file");
  if (!std::ifstream(resolved, std::ios::binary)) return fail("it cannot be opened");
  shape.file = resolved;
}

void readScale(const ObjectReader& r, ShapeSettings& shape) {
  const Json* v = r.find("scale");
  if (!v) return;
  if (v->is_number()) {
    if (const auto s = r.positive("scale", "")) shape.scale = SceneVec::Constant(*s);
    return;
  }
  if (!v->is_array()) {
    r.diag().error(r.pathOf("scale"),
                   "expected a number or an array of 3 numbers, got " + describe(*v));
    return;
  }
  if (const auto s = r.vec3("scale"); s && allPositive(*s, r.pathOf("scale"), "", r.diag()))
    shape.scale = *s;
}

void readShape(const Json& object, const std::string& path, const fs::path& baseDir,
               Diagnostics& diag, ShapeSettings& shape) {
  checkKnownKeys(object, path, keys::kShape, diag);
  const ObjectReader r(object, path, diag);
  const auto typeName = r.string("type", /*required=*/true);
  if (!typeName) return;
  const ShapeInfo* info = nullptr;
  for (const ShapeInfo& s : kShapes)
    if (s.name == *typeName) info = &s;
  if (!info) {
    diag.error(r.pathOf("type"), "unknown shape type " + quoteText(*typeName) +
                                     " (expected box, sphere, capsule, cylinder, convex or mesh)");
    return;
  }
  shape.type = info->type;
  for (std::string_view key : keys::kShape) {
    if (key == "type" || key == info->keys[0] || key == info->keys[1] || !r.has(key)) continue;
    diag.error(r.pathOf(key),
               "not used by a " + std::string(info->name) + " shape (" + takesText(*info) + ")");
  }
  switch (info->type) {
    case ShapeType::Box:
      if (const auto h = r.vec3("half_extents", true);
          h && allPositive(*h, r.pathOf("half_extents"), "m", diag))
        shape.halfExtents = *h;
      break;
    case ShapeType::Capsule:
    case ShapeType::Cylinder:
      if (const auto v = r.positive("height", "m", true)) shape.height = *v;
      [[fallthrough]];
    case ShapeType::Sphere:
      if (const auto v = r.positive("radius", "m", true)) shape.radius = *v;
      break;
    case ShapeType::Convex:
    case ShapeType::Mesh:
      readMeshFile(r, baseDir, shape);
      readScale(r, shape);
      break;
  }
}

void readRotation(const Json& object, const std::string& path, Diagnostics& diag,
                  Eigen::Quaterniond& rotation) {
  checkKnownKeys(object, path, keys::kRotation, diag);
  const ObjectReader r(object, path, diag);
  const auto axis = r.vec3("axis", true);
  const auto angle = r.number("angle_deg", true);
  if (axis && !(axis->norm() > 0)) {
    diag.error(r.pathOf("axis"), "must not be zero");
    return;
  }
  if (angle && !(std::abs(*angle) <= kMaxAngleDeg)) {
    diag.error(r.pathOf("angle_deg"), "must be within ±" + numberText(kMaxAngleDeg) +
                                          " degrees, got " + numberText(*angle));
    return;
  }
  if (axis && angle)
    rotation =
        Eigen::Quaterniond(Eigen::AngleAxisd(*angle * std::numbers::pi / 180, axis->normalized()));
}

}  // namespace

void readBodies(const Json& array, std::string_view path, const fs::path& baseDir,
                Diagnostics& diag, std::vector<BodySettings>& bodies) {
  std::map<std::string, std::size_t> firstWithName;
  for (std::size_t i = 0; i < array.size(); ++i) {
    const std::string p = indexPath(path, i);
    const Json& b = array[i];
    if (!b.is_object()) {
      diag.error(p, "expected an object, got " + describe(b));
      continue;
    }
    const std::size_t errorsBefore = diag.count();
    checkKnownKeys(b, p, keys::kBody, diag);
    const ObjectReader r(b, p, diag);
    BodySettings body;

    if (const auto name = readListName(r, path, i, "it is a bodies.csv field", firstWithName, diag))
      body.name = *name;

    if (const Json* shape = r.object("shape", /*required=*/true))
      readShape(*shape, r.pathOf("shape"), baseDir, diag, body.shape);

    const auto dynamic = r.boolean("dynamic");
    body.density = r.positive("density", "kg/m³");
    body.mass = r.positive("mass", "kg");
    const bool hasDensity = r.has("density"), hasMass = r.has("mass");
    if (hasDensity && hasMass) diag.error(p, "give density or mass, not both");
    if (dynamic == true && !hasDensity && !hasMass)
      diag.error(r.pathOf("dynamic"), "a dynamic body needs density or mass");
    if (dynamic == false && (hasDensity || hasMass))
      diag.error(r.pathOf(hasDensity ? "density" : "mass"),
                 "a static body (dynamic: false) takes no density or mass");
    body.dynamic = dynamic.value_or(hasDensity || hasMass);

    if (const auto v = r.vec3("position")) body.position = *v;
    if (const Json* rot = r.object("rotation"))
      readRotation(*rot, r.pathOf("rotation"), diag, body.rotation);
    if (const auto v = r.vec3("linear_velocity")) body.linearVelocity = *v;
    if (const auto v = r.vec3("angular_velocity")) body.angularVelocity = *v;
    // A static body stands still: Bullet never moves it, so a velocity would
    // only be reported and felt by the fluid as a moving wall.
    if (!body.dynamic)
      for (const char* key : {"linear_velocity", "angular_velocity"})
        if (const SceneVec& v = key[0] == 'l' ? body.linearVelocity : body.angularVelocity;
            r.has(key) && v != SceneVec::Zero())
          diag.error(r.pathOf(key),
                     "a static body (no density or mass, or dynamic: false) does not move; its "
                     "velocity must be [0, 0, 0] (give it a density or mass to set it moving)");
    if (const auto v = r.nonNegative("friction", "")) body.friction = *v;
    if (const auto v = r.nonNegative("adhesion", "m⁴/(kg·s²)")) body.adhesion = *v;
    if (const auto v = r.nonNegative("restitution", "")) {
      if (*v > 1)
        diag.error(r.pathOf("restitution"), "must be <= 1, got " + numberText(*v));
      else
        body.restitution = *v;
    }
    if (diag.count() == errorsBefore) {
      fillPrimitiveGeometry(body);
      bodies.push_back(std::move(body));
    }
  }
}

}  // namespace flotsam::cli
