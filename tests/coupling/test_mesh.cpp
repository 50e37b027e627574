// Triangle meshes (mesh.h, mesh_query.h, mesh_sampling.h) and the leak guard
// (leak_guard.h), each against a truth found another way: mass properties
// against closed-form solids and bounds, inside tests against analytic
// shapes, samples against the primitive sampler and against distances
// measured on the surface, loading against the same geometry in three
// formats, the leak guard against the faces it must push onto.
#include "coupling_test_util.h"

#include <flotsam/coupling/bullet_math.h>
#include <flotsam/coupling/leak_guard.h>
#include <flotsam/coupling/mesh.h>
#include <flotsam/coupling/mesh_query.h>
#include <flotsam/coupling/mesh_sampling.h>
#include <flotsam/coupling/shape_sampling.h>

#include <BulletCollision/CollisionShapes/btBoxShape.h>
#include <BulletCollision/CollisionShapes/btConeShape.h>
#include <BulletCollision/CollisionShapes/btConvexHullShape.h>
#include <BulletCollision/CollisionShapes/btSphereShape.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <numbers>
#include <random>
#include <sstream>
#include <string>
#include <tuple>
#include <vector>

#include <unistd.h>

// Assimp 5.2's ASCII STL reader leaks two small objects when it throws on a
// truncated file (MeshLoading.GivesErrorsNotCrashesForTruncatedAndGarbageFiles
// feeds it one): not ours to fix, and FLOTSAM_SANITIZE builds would fail on
// it. LeakSanitizer reads this hook when it is linked in; otherwise it is an
// unused function.
extern "C" const char* __lsan_default_suppressions() { return "leak:libassimp.so\n"; }

namespace flotsam::coupling {
namespace {

using test::boxSurface;

namespace fs = std::filesystem;

constexpr double kPi = std::numbers::pi;
constexpr Real kR = Real(0.01);  // particle radius of the sampling tests, m
const std::string kMeshDir = FLOTSAM_MESH_DIR;

// Float geometry of ~0.1 m: mass properties are summed in double from float
// corners (1e-8 m), so a relative 1e-5 is far above rounding and far below
// any modelling error a test looks for.
constexpr double kRel = 1e-5;
// Sample positions are float: 1e-3 r is far above rounding of 0.1 m (1e-8
// m) and far below the r between layers.
constexpr Real kGeomEps = Real(1e-3) * kR;

// ---------------------------------------------------------------- builders

// A box [c − e, c + e] as 12 triangles, outward.
TriangleMesh boxMesh(const Vec3& e, const Vec3& c = Vec3::Zero()) {
  TriangleMesh m;
  for (int i = 0; i < 8; ++i)
    m.vertices.push_back(c + Vec3((i & 1) ? e.x() : -e.x(), (i & 2) ? e.y() : -e.y(),
                                  (i & 4) ? e.z() : -e.z()));
  const std::uint32_t f[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                                 {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& q : f) {
    m.triangles.push_back({q[0], q[1], q[2]});
    m.triangles.push_back({q[0], q[2], q[3]});
  }
  return m;
}

// The same box with each face an n × n grid of its own vertices: welding
// must join the faces' rims.
TriangleMesh subdividedBox(const Vec3& e, int n) {
  TriangleMesh m;
  for (int axis = 0; axis < 3; ++axis)
    for (const Real side : {Real(-1), Real(1)}) {
      const int u = (axis + 1) % 3, w = (axis + 2) % 3;
      const std::uint32_t base = std::uint32_t(m.vertices.size());
      for (int i = 0; i <= n; ++i)
        for (int j = 0; j <= n; ++j) {
          Vec3 p;
          p[axis] = side * e[axis];
          p[u] = -e[u] + 2 * e[u] * Real(i) / Real(n);
          p[w] = -e[w] + 2 * e[w] * Real(j) / Real(n);
          m.vertices.push_back(p);
        }
      for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j) {
          const std::uint32_t a = base + std::uint32_t(i * (n + 1) + j), b = a + std::uint32_t(n + 1);
          // (u, w, axis) is right-handed: u × w = +axis.
          if (side > 0) {
            m.triangles.push_back({a, b, b + 1});
            m.triangles.push_back({a, b + 1, a + 1});
          } else {
            m.triangles.push_back({a, b + 1, b});
            m.triangles.push_back({a, a + 1, b + 1});
          }
        }
    }
  weldVertices(m, Real(1e-6) * e.norm());
  return m;
}


// Smallest distance from the origin to a face plane of a mesh about it.
double inscribedRadius(const TriangleMesh& m) {
  double r = 1e300;
  for (const auto& t : m.triangles) {
    const Eigen::Vector3d a = m.vertices[t[0]].cast<double>(), b = m.vertices[t[1]].cast<double>(),
                          c = m.vertices[t[2]].cast<double>();
    r = std::min(r, std::abs((b - a).cross(c - a).normalized().dot(a)));
  }
  return r;
}

double circumscribedRadius(const TriangleMesh& m) {
  double r = 0;
  for (const Vec3& v : m.vertices) r = std::max(r, double(v.cast<double>().norm()));
  return r;
}

TriangleMesh load(const std::string& name, const Vec3& scale = Vec3::Ones()) {
  std::string error;
  auto mesh = loadMesh(kMeshDir + "/" + name, scale, &error);
  EXPECT_TRUE(mesh) << error;
  return mesh ? *mesh : TriangleMesh{};
}

std::vector<Vec3> samplePoints(const TriangleMesh& mesh, MeshSampleLayers layers = MeshSampleLayers::Automatic,
                               Real r = kR, MeshSamples* stats = nullptr) {
  MeshSamplingDef def;
  def.particleRadius = r;
  def.layers = layers;
  std::string error;
  const auto s = sampleMesh(mesh, def, &error);
  EXPECT_TRUE(s) << error;
  if (!s) return {};
  if (stats) *stats = *s;
  return s->points;
}

Real nearest(const std::vector<Vec3>& points, const Vec3& p) {
  Real best = std::numeric_limits<Real>::max();
  for (const Vec3& q : points) best = std::min(best, (q - p).squaredNorm());
  return std::sqrt(best);
}

// Exact signed distance to the box [−e, e].
Real boxSdf(const Vec3& e, const Vec3& p) {
  const Vec3 q = p.cwiseAbs() - e;
  return q.cwiseMax(Vec3::Zero()).norm() + std::min(q.maxCoeff(), Real(0));
}

// Random points on the triangles of a mesh, area weighted, deterministic.
std::vector<Vec3> meshSurface(const TriangleMesh& m, int count, std::uint32_t seed = 7) {
  std::vector<double> cumulative;
  double total = 0;
  for (const auto& t : m.triangles) {
    total += double((m.vertices[t[1]] - m.vertices[t[0]]).cross(m.vertices[t[2]] - m.vertices[t[0]]).norm());
    cumulative.push_back(total);
  }
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> uni(0, 1);
  std::vector<Vec3> out;
  for (int i = 0; i < count; ++i) {
    const auto it = std::lower_bound(cumulative.begin(), cumulative.end(), uni(rng) * total);
    const auto& t = m.triangles[std::size_t(std::min<std::ptrdiff_t>(it - cumulative.begin(),
                                                                     std::ptrdiff_t(m.triangles.size()) - 1))];
    double a = uni(rng), b = uni(rng);
    if (a + b > 1) a = 1 - a, b = 1 - b;
    out.push_back((m.vertices[t[0]].cast<double>() +
                   a * (m.vertices[t[1]] - m.vertices[t[0]]).cast<double>() +
                   b * (m.vertices[t[2]] - m.vertices[t[0]]).cast<double>())
                      .cast<Real>());
  }
  return out;
}

std::vector<std::array<Real, 3>> sortedPoints(const std::vector<Vec3>& points) {
  std::vector<std::array<Real, 3>> out;
  for (const Vec3& p : points) out.push_back({p.x(), p.y(), p.z()});
  std::sort(out.begin(), out.end());
  return out;
}

// A scratch folder for files the tests write, removed afterwards.
struct TempDir {
  fs::path path;
  TempDir() {
    path = fs::temp_directory_path() / ("flotsam_test_mesh_" + std::to_string(::getpid()));
    fs::create_directories(path);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
  std::string write(const std::string& name, const std::string& bytes) const {
    const fs::path p = path / name;
    std::ofstream(p, std::ios::binary) << bytes;
    return p.string();
  }
};

std::string readBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// ---------------------------------------------------------- mass properties

TEST(MeshMassProperties, MatchesAnalyticBoxWhenOffTheOrigin) {
  const Vec3 e(Real(0.1), Real(0.05), Real(0.2)), c(Real(1.5), Real(-0.25), Real(0.75));
  const Real rho = 700;
  const MassProperties p = computeMassProperties(boxMesh(e, c), rho);
  const double m = 8 * double(e.prod()) * rho;
  EXPECT_NEAR(p.volume, 8 * e.prod(), kRel * 8 * e.prod());
  EXPECT_NEAR(p.mass, m, kRel * m);
  EXPECT_LT((p.centreOfMass - c).norm(), 1e-6);
  // I = m (b² + c²) / 3 in half extents, about the centre.
  const double I[3] = {m * (e.y() * e.y() + e.z() * e.z()) / 3, m * (e.z() * e.z() + e.x() * e.x()) / 3,
                       m * (e.x() * e.x() + e.y() * e.y()) / 3};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      EXPECT_NEAR(p.inertia(i, j), i == j ? I[i] : 0, 1e-4 * I[0]) << i << "," << j;
}

// Tonon 2004 ("Explicit exact formulas for the 3-D tetrahedron inertia
// tensor", J. Math. Stat.) in matrix form: ∫ x xᵀ dV = V/20 (Σ vᵢvᵢᵀ + s sᵀ),
// s = Σ vᵢ, over a tetrahedron with corners vᵢ: a formula of the corners
// alone, not of the triangles' divergence integrals.
TEST(MeshMassProperties, MatchesTononFormulaForATetrahedron) {
  const std::array<Eigen::Vector3d, 4> v = {Eigen::Vector3d(0.1, -0.2, 0.05), Eigen::Vector3d(0.45, -0.1, 0.0),
                                            Eigen::Vector3d(0.2, 0.3, 0.1), Eigen::Vector3d(0.15, -0.05, 0.4)};
  TriangleMesh m;
  for (const auto& p : v) m.vertices.push_back(p.cast<Real>());
  double V = (v[1] - v[0]).cross(v[2] - v[0]).dot(v[3] - v[0]) / 6;
  // Outward: faces opposite each corner, wound away from it.
  m.triangles = {{0, 2, 1}, {0, 1, 3}, {1, 2, 3}, {0, 3, 2}};
  if (V < 0) {
    for (auto& t : m.triangles) std::swap(t[1], t[2]);
    V = -V;
  }
  const double rho = 1200;
  const Eigen::Vector3d s = v[0] + v[1] + v[2] + v[3];
  Eigen::Matrix3d C = s * s.transpose();
  for (const auto& p : v) C += p * p.transpose();
  C *= V / 20;
  const Eigen::Vector3d com = s / 4;
  const Eigen::Matrix3d Ccom = C - V * com * com.transpose();
  const Eigen::Matrix3d I = rho * (Ccom.trace() * Eigen::Matrix3d::Identity() - Ccom);

  const MassProperties p = computeMassProperties(m, Real(rho));
  EXPECT_NEAR(p.volume, V, kRel * V);
  EXPECT_LT((p.centreOfMass.cast<double>() - com).norm(), 1e-6);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) EXPECT_NEAR(p.inertia(i, j), I(i, j), 1e-4 * I.trace()) << i << "," << j;
}

// The unit corner tetrahedron's textbook figures: V = 1/6, centre 1/4,
// ∫x² dV = 1/60, ∫xy dV = 1/120 about the origin.
TEST(MeshMassProperties, MatchesTextbookUnitTetrahedron) {
  TriangleMesh m;
  m.vertices = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(0, 0, 1)};
  m.triangles = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  const MassProperties p = computeMassProperties(m, 1);
  EXPECT_NEAR(p.volume, 1.0 / 6, 1e-7);
  EXPECT_LT((p.centreOfMass - Vec3::Constant(Real(0.25))).norm(), 1e-6);
  const double V = 1.0 / 6, c = 0.25;
  const double Ixx = 2.0 / 60 - V * 2 * c * c;  // ∫(y² + z²) − V(cy² + cz²)
  const double Ixy = -(1.0 / 120 - V * c * c);
  EXPECT_NEAR(p.inertia(0, 0), Ixx, 1e-7);
  EXPECT_NEAR(p.inertia(0, 1), Ixy, 1e-7);
  EXPECT_NEAR(p.inertia(1, 2), Ixy, 1e-7);
}

// The icosphere lies between its inscribed ball (radius: the nearest face
// plane) and its circumscribed one (the vertices): volume and the moments
// ∫(y² + z²) dV, whose integrands are ≥ 0, lie between the balls'. Its
// icosahedral symmetry makes the tensor isotropic and the centre the origin.
TEST(MeshMassProperties, IcosphereLiesBetweenItsInscribedAndCircumscribedBalls) {
  const Real R = Real(0.3);
  const Real rho = 1000;
  for (const int level : {1, 3}) {
    const TriangleMesh m = icosphere(R, level);
    const double rin = inscribedRadius(m), rout = circumscribedRadius(m);
    const MassProperties p = computeMassProperties(m, rho);
    EXPECT_GE(p.volume, 4 * kPi / 3 * std::pow(rin, 3) * (1 - kRel)) << level;
    EXPECT_LE(p.volume, 4 * kPi / 3 * std::pow(rout, 3) * (1 + kRel)) << level;
    const double Iin = 8 * kPi / 15 * rho * std::pow(rin, 5), Iout = 8 * kPi / 15 * rho * std::pow(rout, 5);
    for (int i = 0; i < 3; ++i) {
      EXPECT_GE(p.inertia(i, i), Iin * (1 - kRel)) << level;
      EXPECT_LE(p.inertia(i, i), Iout * (1 + kRel)) << level;
      EXPECT_NEAR(p.inertia(i, i), p.inertia(0, 0), 1e-5 * p.inertia(0, 0));
      for (int j = 0; j < 3; ++j)
        if (i != j) {
          EXPECT_NEAR(p.inertia(i, j), 0, 1e-5 * p.inertia(0, 0));
        }
    }
    EXPECT_LT(p.centreOfMass.norm(), 1e-6 * R);
    // The bounds close in as the mesh is refined: level 3 (1280 faces)
    // pins the volume to 1.4%.
    if (level == 3) {
      EXPECT_LT(std::pow(rout / rin, 3) - 1, 0.014);
    }
  }
}

// The L-block asset is two boxes side by side: parallel-axis sums.
TEST(MeshMassProperties, LBlockMatchesItsTwoBoxes) {
  const TriangleMesh m = load("l_block.obj");
  ASSERT_TRUE(checkClosed(m).closed());
  const double L = 0.2, t = 0.06, D = 0.1, rho = 500;
  struct Box {
    Eigen::Vector3d lo, hi;
  };
  const Box boxes[2] = {{{0, 0, -D / 2}, {L, t, D / 2}}, {{0, t, -D / 2}, {t, L, D / 2}}};
  double mass = 0;
  Eigen::Vector3d first = Eigen::Vector3d::Zero();
  for (const Box& b : boxes) {
    const double mb = rho * (b.hi - b.lo).prod();
    mass += mb;
    first += mb * 0.5 * (b.lo + b.hi);
  }
  const Eigen::Vector3d com = first / mass;
  Eigen::Matrix3d I = Eigen::Matrix3d::Zero();
  for (const Box& b : boxes) {
    const Eigen::Vector3d s = b.hi - b.lo, c = 0.5 * (b.lo + b.hi) - com;
    const double mb = rho * s.prod();
    Eigen::Matrix3d Ib = Eigen::Matrix3d::Zero();
    Ib(0, 0) = mb * (s.y() * s.y() + s.z() * s.z()) / 12;
    Ib(1, 1) = mb * (s.z() * s.z() + s.x() * s.x()) / 12;
    Ib(2, 2) = mb * (s.x() * s.x() + s.y() * s.y()) / 12;
    I += Ib + mb * (c.squaredNorm() * Eigen::Matrix3d::Identity() - c * c.transpose());
  }
  const MassProperties p = computeMassProperties(m, Real(rho));
  EXPECT_NEAR(p.mass, mass, kRel * mass);
  EXPECT_LT((p.centreOfMass.cast<double>() - com).norm(), 1e-6);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) EXPECT_NEAR(p.inertia(i, j), I(i, j), 1e-4 * I.trace()) << i << "," << j;
}

TEST(MeshMassProperties, PrincipalFrameDiagonalisesARotatedBox) {
  const Vec3 e(Real(0.3), Real(0.2), Real(0.1));
  const Quat q = Quat(Eigen::AngleAxis<Real>(Real(0.7), Vec3(1, 2, 3).normalized()));
  TriangleMesh m = boxMesh(e);
  for (Vec3& v : m.vertices) v = q * v + Vec3(Real(0.5), 0, Real(-0.2));
  const Real rho = 300;
  const MassProperties p = computeMassProperties(m, rho);
  const double mass = 8 * double(e.prod()) * rho;
  // Smallest moment about the longest axis.
  const double expect[3] = {mass * (e.y() * e.y() + e.z() * e.z()) / 3, mass * (e.x() * e.x() + e.z() * e.z()) / 3,
                            mass * (e.x() * e.x() + e.y() * e.y()) / 3};
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(p.principalMoments[i], expect[i], 1e-4 * expect[2]);
  EXPECT_NEAR(p.principalAxes.determinant(), 1, 1e-5);
  EXPECT_GT(std::abs(p.principalAxes.col(0).dot(q * Vec3::UnitX())), 1 - 1e-5);
  const Mat3 D = p.principalAxes.transpose() * p.inertia * p.principalAxes;
  EXPECT_NEAR(D(0, 1), 0, 1e-5 * expect[2]);
  EXPECT_NEAR(D(1, 2), 0, 1e-5 * expect[2]);
  // In its principal frame the mesh has its centre at the origin and a
  // diagonal tensor.
  const MassProperties local = computeMassProperties(toPrincipalFrame(m, p), rho);
  EXPECT_LT(local.centreOfMass.norm(), 1e-6);
  EXPECT_NEAR(local.inertia(0, 2), 0, 1e-5 * expect[2]);
  EXPECT_NEAR(local.inertia(0, 0), expect[0], 1e-4 * expect[2]);
}

// ------------------------------------------------------- checks for bodies

TEST(MeshValidation, RefusesAnInsideOutMeshForADynamicBody) {
  std::string error;
  EXPECT_FALSE(dynamicMassProperties(flipped(boxMesh(Vec3::Constant(Real(0.1)))), 500, "bodies[2].shape", &error));
  EXPECT_NE(error.find("bodies[2].shape"), std::string::npos) << error;
  EXPECT_NE(error.find("inside out"), std::string::npos) << error;
  EXPECT_TRUE(dynamicMassProperties(boxMesh(Vec3::Constant(Real(0.1))), 500, "", &error)) << error;
}

TEST(MeshValidation, RefusesAnOpenMeshForADynamicBody) {
  TriangleMesh m = boxMesh(Vec3::Constant(Real(0.1)));
  m.triangles.pop_back();
  const MeshTopology topo = checkClosed(m);
  EXPECT_EQ(topo.boundaryEdges, 3u);
  EXPECT_FALSE(topo.closed());
  std::string error;
  EXPECT_FALSE(dynamicMassProperties(m, 500, "box.obj", &error));
  EXPECT_NE(error.find("not closed (3 boundary edges"), std::string::npos) << error;
  EXPECT_FALSE(dynamicMassProperties(load("funnel.obj"), 500, "funnel.obj", &error));
  EXPECT_NE(error.find("not closed"), std::string::npos) << error;
}

// Two triangles back to back: every edge shared twice with opposite
// directions, so closed, but nothing inside.
TEST(MeshValidation, RefusesAZeroVolumeMeshForADynamicBody) {
  TriangleMesh m;
  m.vertices = {Vec3(0, 0, 0), Vec3(Real(0.1), 0, 0), Vec3(0, Real(0.1), 0)};
  m.triangles = {{0, 1, 2}, {0, 2, 1}};
  EXPECT_TRUE(checkClosed(m).closed());
  std::string error;
  EXPECT_FALSE(dynamicMassProperties(m, 500, "", &error));
  EXPECT_NE(error.find("encloses no volume"), std::string::npos) << error;
}

TEST(MeshValidation, RefusesADensityThatIsNotPositive) {
  std::string error;
  const TriangleMesh m = boxMesh(Vec3::Constant(Real(0.1)));
  EXPECT_FALSE(dynamicMassProperties(m, -3, "bodies[0]", &error));
  EXPECT_NE(error.find("density = -3: must be > 0"), std::string::npos) << error;
  EXPECT_FALSE(dynamicMassProperties(m, std::numeric_limits<Real>::quiet_NaN(), "bodies[0]", &error));
}

TEST(MeshTopology, CountsBoundaryNonManifoldAndMisorientedEdges) {
  TriangleMesh m = boxMesh(Vec3::Constant(Real(0.1)));
  std::swap(m.triangles[0][1], m.triangles[0][2]);  // one triangle flipped
  EXPECT_EQ(checkClosed(m).misorientedEdges, 3u);
  TriangleMesh fin;
  fin.vertices = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(0, -1, 0), Vec3(0, 0, 1)};
  fin.triangles = {{0, 1, 2}, {1, 0, 3}, {0, 1, 4}, {0, 0, 2}};
  const MeshTopology t = checkClosed(fin);
  EXPECT_EQ(t.nonManifoldEdges, 1u);
  EXPECT_EQ(t.boundaryEdges, 6u);
  EXPECT_EQ(t.degenerateTriangles, 1u);
  EXPECT_TRUE(checkClosed(boxMesh(Vec3::Ones())).closed());
}

TEST(MeshWelding, JoinsVerticesThatCoincideAndDropsDegenerateTriangles) {
  const TriangleMesh box = subdividedBox(Vec3(Real(0.2), Real(0.1), Real(0.1)), 4);
  EXPECT_EQ(box.vertices.size(), 6u * 25 - 12 * 5 + 8);  // faces' grids, rims shared
  EXPECT_TRUE(checkClosed(box).closed());
  TriangleMesh m;
  m.vertices = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(Real(1e-7), 0, 0), Vec3(1, 0, 0)};
  m.triangles = {{0, 1, 2}, {3, 4, 2}};
  TriangleMesh exact = m;
  EXPECT_EQ(weldVertices(exact, 0), 1u);  // only the exact copy of (1, 0, 0)
  EXPECT_EQ(exact.triangles.size(), 2u);
  EXPECT_EQ(weldVertices(m, Real(1e-6)), 2u);  // (1e-7, 0, 0) joins the origin too
  ASSERT_EQ(m.triangles.size(), 2u);
  EXPECT_EQ(m.triangles[0], m.triangles[1]);
}

// ----------------------------------------------------------------- loading

TEST(MeshLoading, WedgeFromObjStlAndGltfGivesIdenticalSamples) {
  const TriangleMesh obj = load("wedge.obj"), stl = load("wedge.stl"), gltf = load("wedge.gltf");
  ASSERT_EQ(obj.vertices.size(), 6u);
  for (const TriangleMesh* m : {&stl, &gltf}) {
    EXPECT_EQ(m->vertices.size(), 6u);
    EXPECT_EQ(m->triangles.size(), 8u);
    EXPECT_TRUE(checkClosed(*m).closed());
    EXPECT_EQ(sortedPoints(m->vertices), sortedPoints(obj.vertices));
  }
  // The ramp: a right triangle 0.5 × 0.125 m extruded 0.25 m.
  const MassProperties p = computeMassProperties(stl, 1);
  EXPECT_NEAR(p.volume, 0.5 * 0.5 * 0.125 * 0.25, 1e-9);
  const auto a = sortedPoints(samplePoints(obj)), b = sortedPoints(samplePoints(stl)),
             c = sortedPoints(samplePoints(gltf));
  EXPECT_GT(a.size(), 100u);
  EXPECT_EQ(a, b);
  EXPECT_EQ(a, c);
}

TEST(MeshLoading, ScalesEachAxisAndKeepsTheOutsideOutWhenMirrored) {
  const Vec3 scale(2, Real(0.5), -1);  // mirrors z
  const TriangleMesh m = load("wedge.obj", scale);
  const MassProperties p = computeMassProperties(m, 1);
  EXPECT_NEAR(p.volume, 0.5 * 0.5 * 0.125 * 0.25, 1e-9);
  EXPECT_TRUE(checkClosed(m).closed());
  const Aabb box = bounds(m);
  EXPECT_NEAR(box.hi.x(), 0.5, 1e-7);
  EXPECT_NEAR(box.hi.y(), 0.0625, 1e-7);
}

TEST(MeshLoading, GivesAnErrorForAMissingFile) {
  std::string error;
  const std::string path = kMeshDir + "/no_such_mesh.obj";
  EXPECT_FALSE(loadMesh(path, Vec3::Ones(), &error));
  EXPECT_NE(error.find(path), std::string::npos) << error;
  EXPECT_NE(error.find("no such file"), std::string::npos) << error;
  EXPECT_FALSE(loadMesh(kMeshDir, Vec3::Ones(), &error));
  EXPECT_NE(error.find("folder"), std::string::npos) << error;
}

// Points and lines carry no surface: dropped, the triangles kept; a file
// of nothing else holds no triangles.
TEST(MeshLoading, IgnoresPointsAndLines) {
  const TempDir dir;
  const std::string tet = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n";
  std::string error;
  const auto mixed = loadMesh(dir.write("mixed.obj", tet + "l 1 2 3\np 4\n"), Vec3::Ones(), &error);
  ASSERT_TRUE(mixed) << error;
  EXPECT_EQ(mixed->triangles.size(), 4u);
  EXPECT_TRUE(checkClosed(*mixed).closed());
  const std::string path = dir.write("lines.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nl 1 2 3\np 1\n");
  EXPECT_FALSE(loadMesh(path, Vec3::Ones(), &error));
  EXPECT_EQ(error.rfind(path, 0), 0u) << error;
}

TEST(MeshLoading, RefusesAScaleThatIsZeroOrNotFinite) {
  std::string error;
  const std::string path = kMeshDir + "/wedge.obj";
  EXPECT_FALSE(loadMesh(path, Vec3(0, 1, 1), &error));
  EXPECT_NE(error.find("scale[0] = 0: must be finite and non-zero"), std::string::npos) << error;
  EXPECT_FALSE(loadMesh(path, Vec3(1, std::numeric_limits<Real>::infinity(), std::numeric_limits<Real>::quiet_NaN()),
                        &error));
  EXPECT_NE(error.find("scale[1]"), std::string::npos) << error;
  EXPECT_NE(error.find("scale[2]"), std::string::npos) << error;
}

// Truncated copies of real files and bytes of no format: each an error that
// names the file. A truncated OBJ may still be a valid, shorter OBJ (the
// format has no length field): then it must load as a mesh that is not
// closed, so that no dynamic body can come of it.
TEST(MeshLoading, GivesErrorsNotCrashesForTruncatedAndGarbageFiles) {
  const TempDir dir;
  std::mt19937 rng(11);
  std::string garbage(4096, '\0');
  for (char& c : garbage) c = char(rng() & 0xff);
  std::vector<std::string> mustFail;
  for (const std::string ext : {"obj", "stl", "gltf", "glb", "ply", "fbx", "dae", "3ds"}) {
    mustFail.push_back(dir.write("garbage." + ext, garbage));
    mustFail.push_back(dir.write("empty." + ext, ""));
  }
  mustFail.push_back(dir.write("text.stl", "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0"));
  const std::string stl = readBytes(kMeshDir + "/wedge.stl"), gltf = readBytes(kMeshDir + "/wedge.gltf");
  for (const double f : {0.1, 0.5, 0.95}) {
    mustFail.push_back(dir.write("cut" + std::to_string(int(f * 100)) + ".stl", stl.substr(0, std::size_t(f * double(stl.size())))));
    mustFail.push_back(dir.write("cut" + std::to_string(int(f * 100)) + ".gltf", gltf.substr(0, std::size_t(f * double(gltf.size())))));
  }
  const std::string obj = readBytes(kMeshDir + "/boat_hull.obj");
  mustFail.push_back(dir.write("vertices_only.obj", obj.substr(0, obj.size() / 10)));
  for (const std::string& path : mustFail) {
    std::string error;
    EXPECT_FALSE(loadMesh(path, Vec3::Ones(), &error)) << path;
    EXPECT_EQ(error.rfind(path, 0), 0u) << error;
  }
  for (const double f : {0.7, 0.9, 0.99}) {
    const std::string path = dir.write("cut.obj", obj.substr(0, std::size_t(f * double(obj.size()))));
    std::string error;
    const auto m = loadMesh(path, Vec3::Ones(), &error);
    if (m) {
      EXPECT_FALSE(checkClosed(*m).closed()) << f;
    }
  }
}

// A glTF whose one tetrahedron is used by three nodes: translated; rotated
// by a parent and translated by its child; mirrored. Written here so the
// expected corners follow from the transforms by hand.
std::string base64(const std::string& data) {
  static const char* kAlphabet = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  for (std::size_t i = 0; i < data.size(); i += 3) {
    std::uint32_t v = std::uint32_t(std::uint8_t(data[i])) << 16;
    if (i + 1 < data.size()) v |= std::uint32_t(std::uint8_t(data[i + 1])) << 8;
    if (i + 2 < data.size()) v |= std::uint8_t(data[i + 2]);
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += i + 1 < data.size() ? kAlphabet[(v >> 6) & 63] : '=';
    out += i + 2 < data.size() ? kAlphabet[v & 63] : '=';
  }
  return out;
}

TEST(MeshLoading, AppliesEachNodesAccumulatedTransform) {
  const float corners[4][3] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  const std::uint16_t idx[12] = {0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3};
  std::string buffer(reinterpret_cast<const char*>(corners), sizeof corners);
  buffer.append(reinterpret_cast<const char*>(idx), sizeof idx);
  std::ostringstream j;
  j << R"({"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0, 1, 3]}],
  "nodes": [
    {"mesh": 0, "translation": [10, 0, 0]},
    {"rotation": [0, 0, 0.70710678, 0.70710678], "children": [2]},
    {"mesh": 0, "translation": [0, 20, 0]},
    {"mesh": 0, "scale": [-1, 1, 1], "translation": [0, 0, -30]}],
  "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
  "accessors": [
    {"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 1]},
    {"bufferView": 1, "componentType": 5123, "count": 12, "type": "SCALAR"}],
  "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 48}, {"buffer": 0, "byteOffset": 48, "byteLength": 24}],
  "buffers": [{"byteLength": 72, "uri": "data:application/octet-stream;base64,)"
    << base64(buffer) << R"("}]})";
  const TempDir dir;
  const std::string path = dir.write("nodes.gltf", j.str());
  std::string error;
  const auto m = loadMesh(path, Vec3(1, 1, 2), &error);
  ASSERT_TRUE(m) << error;
  EXPECT_EQ(m->vertices.size(), 12u);
  // Rotation +90° about z maps (x, y) to (−y, x); the child's translation
  // (0, 20, 0) is rotated with it to (−20, 0, 0).
  std::vector<Vec3> expect;
  for (const auto& c : corners) {
    expect.emplace_back(c[0] + 10, c[1], 2 * c[2]);
    expect.emplace_back(-(c[1] + 20), c[0], 2 * c[2]);
    expect.emplace_back(-c[0], c[1], 2 * (c[2] - 30));
  }
  const auto have = sortedPoints(m->vertices), want = sortedPoints(expect);
  ASSERT_EQ(have.size(), want.size());
  for (std::size_t i = 0; i < have.size(); ++i)
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(have[i][std::size_t(k)], want[i][std::size_t(k)], 1e-5);
  // Three tetrahedra of volume 1/6 each, doubled by the scale, all outward
  // (the mirrored one had its winding turned).
  EXPECT_NEAR(computeMassProperties(*m, 1).volume, 3 * 2.0 / 6, 1e-5);
  EXPECT_TRUE(checkClosed(*m).closed());
}

// --------------------------------------------------------------- sampling

// The first layer of a mesh cube, like the box primitive's, lies r inside
// each face on an in-plane grid of spacing ≤ 2r, so every surface point is
// within √(r² + 2r²) = √3 r of a first-layer sample (√2 r in the plane, r
// deep); at an edge or a corner exactly √2 r or √3 r to the inner box's.
TEST(MeshSampling, CubeLayersLieAtDepthRAnd2RAndCoverEveryFace) {
  const Vec3 e = Vec3::Constant(Real(0.1));
  MeshSamples stats;
  const std::vector<Vec3> points = samplePoints(boxMesh(e), MeshSampleLayers::Automatic, kR, &stats);
  EXPECT_TRUE(stats.inside);
  EXPECT_EQ(stats.collapsed, 0u);
  EXPECT_EQ(stats.dropped, 0u);
  std::vector<Vec3> first;
  for (const Vec3& p : points) {
    const Real d = boxSdf(e, p);
    const bool one = std::abs(d + kR) < kGeomEps, two = std::abs(d + 2 * kR) < kGeomEps;
    EXPECT_TRUE(one || two) << p.transpose() << " at depth " << -d;
    if (one) first.push_back(p);
  }
  Real worst = 0;
  for (const Vec3& s : boxSurface(e, kR / 4)) worst = std::max(worst, nearest(first, s));
  EXPECT_LE(worst, std::sqrt(Real(3)) * kR + kGeomEps);
}

// The primitive box (sampleShape) and the mesh cube sample the same solid:
// the mesh grid keeps the faces' spacing of 2r up to an inner edge r away,
// where the primitive spreads its grid over the inner box, so the mesh has a
// few more points, and no more than a quarter more.
TEST(MeshSampling, CubeCountMatchesTheBoxPrimitive) {
  const Vec3 e(Real(0.1), Real(0.08), Real(0.06));
  const btBoxShape box(toBullet(e));
  std::string error;
  const auto primitive = sampleShape(box, kR, &error);
  ASSERT_TRUE(primitive) << error;
  const std::vector<Vec3> mesh = samplePoints(boxMesh(e));
  const double ratio = double(mesh.size()) / double(primitive->size());
  EXPECT_GT(ratio, 0.9) << mesh.size() << " vs " << primitive->size();
  EXPECT_LT(ratio, 1.25) << mesh.size() << " vs " << primitive->size();
  Aabb a{mesh[0], mesh[0]}, b{(*primitive)[0], (*primitive)[0]};
  for (const Vec3& p : mesh) a = {a.lo.cwiseMin(p), a.hi.cwiseMax(p)};
  for (const Vec3& p : *primitive) b = {b.lo.cwiseMin(p), b.hi.cwiseMax(p)};
  EXPECT_LT((a.hi - b.hi).norm(), kGeomEps);
  EXPECT_LT((a.lo - b.lo).norm(), kGeomEps);
}

// A concave body: across its inner (reflex) edge the layers follow the
// rounded offset, a quarter circle of radius r (first layer) and 2r
// (second) around the edge, and cover it like a flat face. Everywhere the
// first layer is within √3 r of the surface; the second within 2√3 r (its
// inner corner is 2r in along each axis from a convex corner).
TEST(MeshSampling, LBlockLayersCoverItsConcaveEdge) {
  const TriangleMesh m = load("l_block.obj");
  MeshSamples stats;
  const std::vector<Vec3> points = samplePoints(m, MeshSampleLayers::Automatic, kR, &stats);
  EXPECT_EQ(stats.collapsed, 0u);
  const MeshQuery query(m);
  std::vector<Vec3> first, second;
  for (const Vec3& p : points) {
    const Real d = query.signedDistance(p);
    if (std::abs(d + kR) < kGeomEps)
      first.push_back(p);
    else if (std::abs(d + 2 * kR) < kGeomEps)
      second.push_back(p);
    else
      ADD_FAILURE() << p.transpose() << " at depth " << -d;
  }
  Real worst1 = 0, worst2 = 0;
  for (const Vec3& s : meshSurface(m, 4000)) {
    worst1 = std::max(worst1, nearest(first, s));
    worst2 = std::max(worst2, nearest(second, s));
  }
  EXPECT_LE(worst1, std::sqrt(Real(3)) * kR * Real(1.01));
  EXPECT_LE(worst2, 2 * std::sqrt(Real(3)) * kR * Real(1.01));
  // On the arcs around the inner edge (x = y = 0.06 m, solid towards −x and
  // −y), 2r or more from the end caps: samples ≤ 2r apart along and across
  // them leave every arc point within √2 r of one.
  const Real c = Real(0.06);
  Real arc1 = 0, arc2 = 0;
  for (int k = 0; k <= 40; ++k)
    for (int a = 0; a <= 8; ++a) {
      const Real z = Real(-0.03 + 0.06 * k / 40), theta = Real(kPi / 2 * a / 8);
      const Vec3 dir(-std::cos(theta), -std::sin(theta), 0);
      arc1 = std::max(arc1, nearest(first, Vec3(c, c, z) + kR * dir));
      arc2 = std::max(arc2, nearest(second, Vec3(c, c, z) + 2 * kR * dir));
    }
  EXPECT_LE(arc1, std::sqrt(Real(2)) * kR * Real(1.01));
  EXPECT_LE(arc2, std::sqrt(Real(2)) * kR * Real(1.01));
}

// A sphere finer than r: its corners are thinned to about the density of a
// 2r grid, and the layers still lie at r and 2r and cover the surface.
TEST(MeshSampling, FineIcosphereIsThinnedAndStillCovered) {
  const Real R = Real(0.3), r = Real(0.02);
  const TriangleMesh m = icosphere(R, 5);  // 20480 triangles, edges 0.6 r
  MeshSamples stats;
  const std::vector<Vec3> points = samplePoints(m, MeshSampleLayers::Automatic, r, &stats);
  const double grid = 4 * kPi * double(R) * double(R) / (4 * double(r) * double(r));
  EXPECT_LT(double(stats.surfacePoints), 3 * grid) << stats.surfacePoints << " of " << m.vertices.size();
  EXPECT_GT(double(stats.surfacePoints), grid);
  const MeshQuery query(m);
  std::vector<Vec3> first;
  for (const Vec3& p : points) {
    const Real d = query.signedDistance(p);
    EXPECT_TRUE(std::abs(d + r) < Real(1e-3) * r || std::abs(d + 2 * r) < Real(1e-3) * r) << -d / r;
    if (std::abs(d + r) < Real(1e-3) * r) first.push_back(p);
  }
  Real worst = 0;
  for (const Vec3& s : meshSurface(m, 3000)) worst = std::max(worst, nearest(first, s));
  EXPECT_LE(worst, std::sqrt(Real(3)) * r);
}

// A plate 1.2 r thick has no set at depth r or 2r: its samples go midway
// between its faces.
TEST(MeshSampling, ThinPlateCollapsesToItsMiddle) {
  const Vec3 e(5 * kR, Real(0.6) * kR, 5 * kR);
  MeshSamples stats;
  const std::vector<Vec3> points = samplePoints(boxMesh(e), MeshSampleLayers::Automatic, kR, &stats);
  EXPECT_GT(stats.collapsed, 0u);
  for (const Vec3& p : points) {
    EXPECT_LT(boxSdf(e, p), 0) << p.transpose();
    if (std::abs(p.x()) < 3 * kR && std::abs(p.z()) < 3 * kR) {
      EXPECT_NEAR(p.y(), 0, kGeomEps);
    }
  }
}

// An open funnel gets one layer on its surface, covering it within √2 r.
TEST(MeshSampling, OpenFunnelGetsOneLayerOnItsSurface) {
  const TriangleMesh m = load("funnel.obj");
  MeshSamples stats;
  const std::vector<Vec3> points = samplePoints(m, MeshSampleLayers::Automatic, kR, &stats);
  EXPECT_FALSE(stats.inside);
  const MeshQuery query(m);
  for (const Vec3& p : points) EXPECT_LT(std::abs(query.signedDistance(p)), kGeomEps);
  Real worst = 0;
  for (const Vec3& s : meshSurface(m, 3000)) worst = std::max(worst, nearest(points, s));
  EXPECT_LE(worst, std::sqrt(Real(2)) * kR * Real(1.01));
}

TEST(MeshSampling, DoesNotDependOnVertexOrTriangleOrder) {
  const TriangleMesh m = load("boat_hull.obj");
  TriangleMesh shuffled;
  std::mt19937 rng(3);
  std::vector<std::uint32_t> perm(m.vertices.size());
  for (std::size_t i = 0; i < perm.size(); ++i) perm[i] = std::uint32_t(i);
  std::shuffle(perm.begin(), perm.end(), rng);
  shuffled.vertices.resize(m.vertices.size());
  for (std::size_t i = 0; i < perm.size(); ++i) shuffled.vertices[perm[i]] = m.vertices[i];
  for (const auto& t : m.triangles) {
    const std::array<std::uint32_t, 3> p = {perm[t[0]], perm[t[1]], perm[t[2]]};
    const std::size_t k = rng() % 3;  // rotate the corners, keep the winding
    shuffled.triangles.push_back({p[k], p[(k + 1) % 3], p[(k + 2) % 3]});
  }
  std::shuffle(shuffled.triangles.begin(), shuffled.triangles.end(), rng);
  EXPECT_EQ(sortedPoints(samplePoints(m)), sortedPoints(samplePoints(shuffled)));
}

TEST(MeshSampling, RefusesABadRadiusAndInsideLayersForAnOpenMesh) {
  std::string error;
  MeshSamplingDef def;
  def.particleRadius = -1;
  EXPECT_FALSE(sampleMesh(boxMesh(Vec3::Ones()), def, &error));
  EXPECT_NE(error.find("particle radius = -1"), std::string::npos) << error;
  def.particleRadius = kR;
  def.layers = MeshSampleLayers::Inside;
  EXPECT_FALSE(sampleMesh(load("funnel.obj"), def, &error));
  EXPECT_NE(error.find("closed mesh"), std::string::npos) << error;
  EXPECT_FALSE(sampleMesh(TriangleMesh{}, def, &error));
}

// ------------------------------------------------------------------ queries

TEST(MeshQuery, InsideTestAndDistanceMatchTheAnalyticBox) {
  const Vec3 e(Real(0.1), Real(0.2), Real(0.15));
  const MeshQuery query(subdividedBox(e, 3));
  std::mt19937 rng(5);
  std::uniform_real_distribution<Real> uni(-Real(1.5), Real(1.5));
  int checked = 0;
  for (int i = 0; i < 4000; ++i) {
    const Vec3 p = Vec3(uni(rng), uni(rng), uni(rng)).cwiseProduct(e);
    const Real d = boxSdf(e, p);
    if (std::abs(d) < Real(1e-5)) continue;
    EXPECT_EQ(query.contains(p), d < 0) << p.transpose();
    EXPECT_NEAR(query.signedDistance(p), d, Real(1e-6)) << p.transpose();
    ++checked;
  }
  EXPECT_GT(checked, 3900);
  // Points on the faces' diagonals and the centre, where rays meet edges.
  EXPECT_TRUE(query.contains(Vec3::Zero()));
  EXPECT_TRUE(query.contains(Vec3(Real(0.05), Real(0.1), Real(0.075))));
  EXPECT_FALSE(query.contains(Vec3(Real(0.15), Real(0.3), Real(0.225))));
  const auto hit = query.castRay(Vec3(-1, 0, 0), Vec3(1, 0, 0), 10);
  ASSERT_TRUE(hit);
  EXPECT_NEAR(*hit, 1 - e.x(), 1e-6);
}

// The icosphere lies between its inscribed and circumscribed spheres: inside
// the one it is inside, outside the other outside, and its distance lies
// between the two spheres' distances.
TEST(MeshQuery, InsideTestAndDistanceMatchTheSphereUpToItsFacets) {
  const Real R = Real(0.3);
  const TriangleMesh m = icosphere(R, 3);
  const Real rin = Real(inscribedRadius(m)), rout = Real(circumscribedRadius(m));
  const MeshQuery query(m);
  std::mt19937 rng(9);
  std::uniform_real_distribution<Real> uni(-2 * R, 2 * R);
  int inside = 0;
  for (int i = 0; i < 3000; ++i) {
    const Vec3 p(uni(rng), uni(rng), uni(rng));
    const Real n = p.norm();
    const Real d = query.signedDistance(p);
    EXPECT_GE(d, n - rout - Real(1e-6));
    EXPECT_LE(d, n - rin + Real(1e-6));
    if (n < rin - Real(1e-5)) {
      EXPECT_TRUE(query.contains(p)) << p.transpose();
      ++inside;
    } else if (n > rout + Real(1e-5)) {
      EXPECT_FALSE(query.contains(p)) << p.transpose();
    }
  }
  EXPECT_GT(inside, 100);
}

// --------------------------------------------------------------- leak guard

TEST(LeakGuard, PushesAParticleInsideABoxToItsFaceAndStopsItsInwardMotion) {
  const btBoxShape shape(btVector3(Real(0.2), Real(0.1), Real(0.3)));
  std::string error;
  const auto solid = ConvexSupport::fromShape(shape, &error);
  ASSERT_TRUE(solid) << error;
  std::vector<Vec3> x = {Vec3(Real(0.05), Real(0.08), Real(0.02)), Vec3(Real(0.05), Real(0.13), 0),
                         Vec3(Real(0.05), Real(-0.09), 0)};
  std::vector<Vec3> v = {Vec3(1, -2, Real(0.5)), Vec3(0, -1, 0), Vec3(0, -1, 0)};
  EXPECT_EQ(rescueParticles(*solid, x, v), 2u);
  EXPECT_NEAR(x[0].y(), 0.1, 1e-5);  // on the +y face, 2 cm up
  EXPECT_NEAR(x[0].x(), 0.05, 1e-6);
  EXPECT_NEAR(x[0].z(), 0.02, 1e-6);
  EXPECT_LT((v[0] - Vec3(1, 0, Real(0.5))).norm(), 1e-5);  // inward part gone, the rest kept
  EXPECT_EQ(x[1], Vec3(Real(0.05), Real(0.13), 0));         // outside: untouched
  EXPECT_EQ(v[1], Vec3(0, -1, 0));
  EXPECT_NEAR(x[2].y(), -0.1, 1e-5);                        // out through −y,
  EXPECT_EQ(v[2], Vec3(0, -1, 0));                          // already moving out
  // Once out, it stays out: the next call finds nothing.
  EXPECT_EQ(rescueParticles(*solid, x, v), 0u);
}

TEST(LeakGuard, PushesAParticleInsideAHullOntoTheFaceAboveIt) {
  // A tetrahedron; the particle sits just under its slanted face.
  btConvexHullShape hull;
  const Vec3 corners[4] = {Vec3(0, 0, 0), Vec3(Real(0.3), 0, 0), Vec3(0, Real(0.3), 0), Vec3(0, 0, Real(0.3))};
  for (const Vec3& c : corners) hull.addPoint(toBullet(c - Vec3::Constant(Real(0.075))));
  std::string error;
  const auto solid = ConvexSupport::fromShape(hull, &error);
  ASSERT_TRUE(solid) << error;
  const Vec3 n = Vec3::Ones().normalized();  // the slanted face x + y + z = 0.3
  const Vec3 onFace = Vec3::Constant(Real(0.1)) - Vec3::Constant(Real(0.075));
  const Real depth = Real(0.01);
  std::vector<Vec3> x = {onFace - depth * n};
  const Vec3 tangent = Vec3(1, -1, 0).normalized();
  std::vector<Vec3> v = {-3 * n + 2 * tangent};
  ASSERT_EQ(rescueParticles(*solid, x, v), 1u);
  EXPECT_LT((x[0] - onFace).norm(), 1e-5);
  EXPECT_LT((v[0] - 2 * tangent).norm(), 1e-5);
  const auto pen = findPenetration(*solid, onFace - depth * n);
  ASSERT_TRUE(pen);
  EXPECT_NEAR(pen->depth, depth, 1e-5);
  EXPECT_GT(pen->normal.dot(n), 1 - 1e-5);
}

// A plank: a point on its long axis, 0.8 of the way to its end, is 0.1 m
// under the top and bottom and 0.2 m inside the end. It goes out through
// the nearest face, not along the ray from the centre.
TEST(LeakGuard, TakesTheNearestWayOutOfAFlatBox) {
  const btBoxShape shape(btVector3(1, Real(0.1), 1));
  std::string error;
  const auto solid = ConvexSupport::fromShape(shape, &error);
  ASSERT_TRUE(solid) << error;
  for (const Vec3& p : {Vec3(Real(0.8), 0, 0), Vec3(Real(0.8), Real(0.03), Real(0.5)), Vec3(0, 0, 0)}) {
    const auto pen = findPenetration(*solid, p);
    ASSERT_TRUE(pen) << p.transpose();
    EXPECT_NEAR(pen->depth, 0.1 - std::abs(double(p.y())), 1e-5) << p.transpose();
    EXPECT_GT(std::abs(pen->normal.y()), 1 - 1e-5) << p.transpose();
  }
}

// A cone is known to the guard only by Bullet's support mapping (with the
// margin Bullet adds outside it): MPR and EPA find the way out. A point
// above the middle of the base leaves through it, 0.05 m + the margin down.
TEST(LeakGuard, PushesOutOfAShapeKnownOnlyByItsSupport) {
  const btConeShape cone(Real(0.2), Real(0.4));  // apex at y = 0.2, base at −0.2
  std::string error;
  const auto solid = ConvexSupport::fromShape(cone, &error);
  ASSERT_TRUE(solid) << error;
  EXPECT_FALSE(solid->nearestFaceNormal(Vec3::Zero()));
  std::vector<Vec3> x = {Vec3(Real(0.01), Real(-0.15), Real(0.02))};
  std::vector<Vec3> v = {Vec3(0, Real(0.5), 0)};
  ASSERT_EQ(rescueParticles(*solid, x, v), 1u);
  const double margin = double(cone.getMargin());
  EXPECT_NEAR(x[0].y(), -0.2 - margin, 1e-4);
  EXPECT_NEAR(x[0].x(), 0.01, 1e-4);
  EXPECT_FALSE(findPenetration(*solid, x[0]));
  EXPECT_LT(v[0].norm(), 1e-6);  // it was moving up, into the cone
}

TEST(LeakGuard, SphereDepthIsExact) {
  const btSphereShape sphere(Real(0.2));
  std::string error;
  const auto solid = ConvexSupport::fromShape(sphere, &error);
  ASSERT_TRUE(solid) << error;
  const Vec3 p(Real(0.05), Real(-0.1), Real(0.08));
  const auto pen = findPenetration(*solid, p);
  ASSERT_TRUE(pen);
  EXPECT_NEAR(pen->depth, 0.2 - double(p.norm()), 1e-5);
  EXPECT_GT(pen->normal.dot(p.normalized()), 1 - 1e-4);
  EXPECT_FALSE(findPenetration(*solid, Vec3(Real(0.2), Real(0.1), 0)));
  EXPECT_FALSE(ConvexSupport::fromPoints({Vec3::Zero(), Vec3::UnitX(), Vec3::UnitY(), Vec3(1, 1, 0)}, &error));
  EXPECT_NE(error.find("coplanar"), std::string::npos) << error;
}

TEST(LeakGuard, PushesAParticleOutOfAClosedMeshObstacle) {
  const TriangleMesh m = load("l_block.obj");
  const MeshQuery query(m);
  std::vector<Vec3> x = {Vec3(Real(0.1), Real(0.055), 0), Vec3(Real(0.1), Real(0.1), 0)};
  std::vector<Vec3> v = {Vec3(Real(0.3), -1, 0), Vec3(0, -1, 0)};
  EXPECT_EQ(rescueParticles(query, x, v), 1u);
  EXPECT_NEAR(x[0].y(), 0.06, 1e-5);  // up through the leg's top face
  EXPECT_NEAR(x[0].x(), 0.1, 1e-6);
  EXPECT_LT((v[0] - Vec3(Real(0.3), 0, 0)).norm(), 1e-6);
  EXPECT_EQ(x[1], Vec3(Real(0.1), Real(0.1), 0));  // in the L's notch: outside
}

// --------------------------------------------------------------- the boat

// Volume and first moments of the part of a closed mesh below y = c, by the
// divergence theorem with fields that vanish on the water plane (so the cut
// needs no lid): V = ∫(y − c) n_y dA, ∫x dV = ∫x (y − c) n_y dA, and
// ∫(y − c) dV = ∫(y − c)²/2 n_y dA over the triangles clipped to y ≤ c.
struct Submerged {
  double volume = 0;
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
};

Submerged submerged(const std::vector<Eigen::Vector3d>& v, const TriangleMesh& m, double c) {
  double V = 0, mx = 0, my = 0, mz = 0;
  for (const auto& t : m.triangles) {
    std::vector<Eigen::Vector3d> poly;
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d& a = v[t[std::size_t(k)]];
      const Eigen::Vector3d& b = v[t[std::size_t((k + 1) % 3)]];
      if (a.y() <= c) poly.push_back(a);
      if ((a.y() <= c) != (b.y() <= c)) poly.push_back(a + (b - a) * ((c - a.y()) / (b.y() - a.y())));
    }
    for (std::size_t k = 1; k + 1 < poly.size(); ++k) {
      const Eigen::Vector3d& p0 = poly[0];
      const Eigen::Vector3d& p1 = poly[k];
      const Eigen::Vector3d& p2 = poly[k + 1];
      const double ny = (p1 - p0).cross(p2 - p0).y() / 2;  // n_y · area
      const double f[3] = {p0.y() - c, p1.y() - c, p2.y() - c};
      const double fs = f[0] + f[1] + f[2];
      // ∫ g h dA = A/12 (Σ gᵢhᵢ + Σgᵢ Σhᵢ) for linear g, h.
      auto pair = [&](const double g[3]) {
        return (g[0] * f[0] + g[1] * f[1] + g[2] * f[2] + (g[0] + g[1] + g[2]) * fs) / 12;
      };
      const double gx[3] = {p0.x(), p1.x(), p2.x()}, gz[3] = {p0.z(), p1.z(), p2.z()};
      V += ny * fs / 3;
      mx += ny * pair(gx);
      mz += ny * pair(gz);
      my += ny * pair(f) / 2;
    }
  }
  Submerged s;
  s.volume = V;
  if (V > 0) s.centre = Eigen::Vector3d(mx / V, my / V + c, mz / V);
  return s;
}

// The level at which the submerged volume equals `volume` (bisection).
double waterline(const std::vector<Eigen::Vector3d>& v, const TriangleMesh& m, double volume) {
  double lo = 1e300, hi = -1e300;
  for (const auto& p : v) lo = std::min(lo, p.y()), hi = std::max(hi, p.y());
  for (int i = 0; i < 80; ++i) {
    const double mid = 0.5 * (lo + hi);
    (submerged(v, m, mid).volume < volume ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

// At half the water's density the hull floats deck up: it settles at the
// trim (pitch about z) where its buoyancy acts under its centre of mass,
// with the deck clear of the water, and from there a heel about its length
// (x) or a further pitch is met by a buoyancy torque that turns it back.
TEST(BoatHull, FloatsUprightAtHalfTheWatersDensity) {
  const TriangleMesh m = load("boat_hull.obj");
  ASSERT_TRUE(checkClosed(m).closed());
  const double rhoWater = 1000, rhoBoat = 500;
  std::string error;
  const auto props = dynamicMassProperties(m, Real(rhoBoat), "boat_hull.obj", &error);
  ASSERT_TRUE(props) << error;
  const Eigen::Vector3d G = props->centreOfMass.cast<double>();
  const double displaced = double(props->mass) / rhoWater;
  std::vector<Eigen::Vector3d> upright;
  for (const Vec3& p : m.vertices) upright.push_back(p.cast<double>());
  const auto turned = [&](const std::vector<Eigen::Vector3d>& v, const Eigen::Vector3d& axis, double angle) {
    const Eigen::Matrix3d Rm = Eigen::AngleAxisd(angle, axis).toRotationMatrix();
    std::vector<Eigen::Vector3d> out;
    for (const auto& p : v) out.push_back(G + Rm * (p - G));
    return out;
  };
  // Torque of the buoyancy (upwards through B) about G, world frame.
  const auto torque = [&](const std::vector<Eigen::Vector3d>& v) {
    const Submerged s = submerged(v, m, waterline(v, m, displaced));
    EXPECT_NEAR(s.volume, displaced, 1e-6 * displaced);
    return Eigen::Vector3d((s.centre - G).cross(Eigen::Vector3d::UnitY() * (rhoWater * 9.81 * displaced)));
  };
  const Eigen::Vector3d z = Eigen::Vector3d::UnitZ(), x = Eigen::Vector3d::UnitX();
  double lo = -0.3, hi = 0.3;  // trim angle, rad: the torque about z changes sign across it
  ASSERT_LT(torque(turned(upright, z, lo)).z() * torque(turned(upright, z, hi)).z(), 0);
  for (int i = 0; i < 50; ++i) {
    const double mid = 0.5 * (lo + hi);
    (torque(turned(upright, z, mid)).z() * torque(turned(upright, z, lo)).z() > 0 ? lo : hi) = mid;
  }
  const double trim = 0.5 * (lo + hi);
  EXPECT_LT(std::abs(trim), 0.1) << "trim, rad";
  const std::vector<Eigen::Vector3d> level = turned(upright, z, trim);
  const double water = waterline(level, m, displaced);
  double deck = 1e300;
  for (std::size_t i = 0; i < level.size(); ++i)
    if (std::abs(upright[i].y() - 0.05) < 1e-6) deck = std::min(deck, level[i].y());
  EXPECT_GT(deck - water, 0.005) << "freeboard at the lowest deck point, m";
  // Restoring torques: opposite to the heel, at least 1 mm of righting arm.
  for (const auto& [axis, angle] : {std::pair{x, 0.15}, std::pair{x, -0.15}, std::pair{z, 0.05},
                                    std::pair{z, -0.05}}) {
    const double t = torque(turned(level, axis, angle)).dot(axis);
    EXPECT_LT(t * angle, 0) << "axis " << axis.transpose() << ", angle " << angle;
    EXPECT_GT(std::abs(t) / (rhoWater * 9.81 * displaced), 0.001) << "righting arm, m";
  }
}

}  // namespace
}  // namespace flotsam::coupling
