// Surface tension and adhesion after Akinci et al. 2013
// (FluidDef::surfaceTensionModel "akinci2013", BoundaryDef::adhesion), each
// against a truth of its own: the Laplace pressure of resting droplets
// (Δp = 2σ/R), a droplet's l = 2 oscillation at Rayleigh's period
// (ω² = 8σ/(ρR³)), a block turning into a sphere of its volume, and wetting
// that grows with the adhesion. All in zero gravity, r = 1 mm.
#include "fluid_test_util.h"

#include <flotsam/fluid_world.h>
#include <flotsam/sampling.h>

#include <gtest/gtest.h>
#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

namespace flotsam {
namespace {

constexpr double kRadius = 0.001;  // particle radius, m
constexpr double kRho0 = 1000;

FluidDef zeroGravity(double gamma, double nu) {
  FluidDef def;
  def.particleRadius = Real(kRadius);
  def.gravity = Vec3::Zero();
  def.sleep = false;
  def.viscosity = Real(nu);
  def.surfaceTension = Real(gamma);
  def.surfaceTensionModel = "akinci2013";
  return def;
}

void addDroplet(FluidWorld& w, const Vec3& c, double R) {
  w.addBlock(c - Vec3::Constant(Real(R)), c + Vec3::Constant(Real(R)), Vec3::Zero(),
             [&](const Vec3& x) { return double((x - c).norm()) < R; });
}

Vec3 centroid(const FluidWorld& w) {
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (const Vec3& x : w.positions()) c += x.cast<double>();
  return (c / double(w.particleCount())).cast<Real>();
}

// Akinci et al. 2013's cohesion kernel (their eq. 2), written out here.
double cohesionKernel(double r, double h) {
  if (r <= 0 || r > h) return 0;
  const double k = 32 / (std::numbers::pi * std::pow(h, 9));
  const double d = std::pow(h - r, 3) * std::pow(r, 3);
  return 2 * r > h ? k * d : k * (2 * d - std::pow(h, 6) / 64);
}

// The mechanical pressure, Pa, averaged over the particles within `radius`
// of the centroid: the solver's pressure plus the virial (ρ_i/6m) Σ_j x_ij·F_ij
// of the cohesion's pair forces F_ij = −γ m² K_ij C(|x_ij|) x̂_ij (the
// curvature term vanishes in the bulk, where the normals do).
double corePressure(const FluidWorld& w, double radius) {
  const Vec3 c = centroid(w);
  const double h = 4 * kRadius, m = double(w.particleMass());
  const double gamma = double(w.def().surfaceTension);
  const auto x = w.positions();
  const auto rho = w.densities();
  double sum = 0;
  int count = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (!(double((x[i] - c).norm()) < radius)) continue;
    double virial = 0;
    for (std::size_t j = 0; j < x.size(); ++j) {
      const double d = double((x[i] - x[j]).norm());
      if (j == i || d > h) continue;
      const double K = 2 * kRho0 / (double(rho[i]) + double(rho[j]));
      virial -= gamma * m * m * K * cohesionKernel(d, h) * d;
    }
    sum += double(w.pressures()[i]) + virial * double(rho[i]) / (6 * m);
    ++count;
  }
  return count ? sum / count : 0;
}

// σ from the Laplace pressure 2σ/R of a droplet of radius R left to rest
// (a high viscosity damps its settling: the l = 2 mode as exp(−5νt/R²),
// to 1e-4 of its start by t = 0.35 s at R = 14 mm; at half this ν, still
// settling, the two radii gave 0.175 and 0.111 N/m), N/m.
double laplaceSigma(double gamma, double R) {
  FluidDef def = zeroGravity(gamma, 1e-3);
  def.maxDensityError = Real(1e-4);  // the core's pressure to 0.01% of ρ0 c²-free units
  auto w = test::createWorld(def);
  if (!w) return 0;
  addDroplet(*w, Vec3::Zero(), R);
  double sum = 0;
  int samples = 0;
  while (w->time() < 0.5) {
    (void)w->step({.threads = 2});
    if (w->time() > 0.35 && w->steps() % 4 == 0) {
      sum += corePressure(*w, R / 2);
      ++samples;
    }
  }
  return sum / samples * R / 2;
}

TEST(SurfaceTensionAkinci2013, LaplacePressureOfRestingDropletsFallsAsOneOverTheRadius) {
  // The core's pressure is the difference of the solver's (~130 Pa) and the
  // cohesion's virial (~−110 Pa): a few % of either is 10% of σ.
  constexpr double kTolerance = 0.15;
  const double gamma = 1;
  const double expected = akinci2013SurfaceTension(zeroGravity(gamma, 0));
  for (const double R : {0.010, 0.014}) {
    const double sigma = laplaceSigma(gamma, R);
    std::printf("[ measured ] R = %.0f mm: sigma = %.4f N/m (akinci2013SurfaceTension %.4f)\n",
                R * 1e3, sigma, expected);
    EXPECT_NEAR(sigma, expected, kTolerance * expected) << "R = " << R;
  }
}

// The droplet's l = 2 deformation <z²> − (<x²> + <y²>)/2 about its centroid, m².
double deformation(const FluidWorld& w) {
  const Vec3 c = centroid(w);
  double d = 0;
  for (const Vec3& p : w.positions()) {
    const Eigen::Vector3d x = (p - c).cast<double>();
    d += x.z() * x.z() - 0.5 * (x.x() * x.x() + x.y() * x.y());
  }
  return d / double(w.particleCount());
}

// The first period of a droplet of radius R (settled first) set oscillating
// in its l = 2 mode by the potential flow v = A (−x/2, −y/2, z), s: the time
// from the deformation's first sign change to its third, each counted once
// the deformation has passed a fifth of the extremum before it with the new
// sign (the settled lattice's jitter crosses zero too). The first period
// only: the mode loses ~90% of its amplitude per period to the scheme's
// damping (README, "Surface tension"), and the cycles after it run ~10%
// faster at amplitudes near the lattice's own drift.
double oscillationPeriod(const FluidDef& def, double R, double amplitude) {
  FluidDef settling = def;
  settling.viscosity = Real(1e-3);
  auto settle = test::createWorld(settling);
  auto w = test::createWorld(def);
  if (!settle || !w) return 0;
  addDroplet(*settle, Vec3::Zero(), R);
  while (settle->time() < 0.15) (void)settle->step({.threads = 2});
  const Vec3 c0 = centroid(*settle);
  std::vector<Vec3> xs, vs;
  for (const Vec3& p : settle->positions()) {
    xs.push_back(p - c0);
    vs.push_back(Real(amplitude) * Vec3(-xs.back().x() / 2, -xs.back().y() / 2, xs.back().z()));
  }
  w->addParticles(xs, vs);
  double extremum = 0, last = deformation(*w), lastT = 0, zeroAt = -1;
  bool positive = true;
  std::vector<double> crossings;
  while (w->time() < 1 && crossings.size() < 3) {
    (void)w->step({.threads = 2});
    const double d = deformation(*w), t = w->time();
    if ((d > 0) != (last > 0)) zeroAt = lastT + (t - lastT) * last / (last - d);
    if ((d > 0) == positive) {
      extremum = std::max(extremum, std::abs(d));
    } else if (std::abs(d) > 0.2 * extremum && zeroAt >= 0) {
      crossings.push_back(zeroAt);
      positive = d > 0;
      extremum = std::abs(d);
    }
    last = d;
    lastT = t;
  }
  return crossings.size() == 3 ? crossings[2] - crossings[0] : 0;
}

TEST(SurfaceTensionAkinci2013, ADropletOscillatesAtRayleighsPeriod) {
  // σ is known to 10% (the Laplace pressures it stands on scatter by that
  // much), the period to 5% from it; 2% more for a 20% deformation's
  // anharmonicity and the crossings' timing. Inviscid (ν = 0).
  constexpr double kTolerance = 0.07;
  const FluidDef def = zeroGravity(1, 0);
  const double sigma = akinci2013SurfaceTension(def);
  for (const double R : {0.012}) {
    const double omega = std::sqrt(8 * sigma / (kRho0 * R * R * R));
    const double rayleigh = 2 * std::numbers::pi / omega;
    const double period = oscillationPeriod(def, R, 0.2 * omega);
    std::printf("[ measured ] R = %.0f mm: period %.4f s, Rayleigh %.4f s\n", R * 1e3, period,
                rayleigh);
    EXPECT_NEAR(period, rayleigh, kTolerance * rayleigh) << "R = " << R;
  }
}

// Principal moments of inertia per unit mass about the centroid, ascending, m².
Eigen::Vector3d principalMoments(const FluidWorld& w) {
  const Vec3 c = centroid(w);
  Eigen::Matrix3d I = Eigen::Matrix3d::Zero();
  for (const Vec3& p : w.positions()) {
    const Eigen::Vector3d x = (p - c).cast<double>();
    I += x.squaredNorm() * Eigen::Matrix3d::Identity() - x * x.transpose();
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(I / double(w.particleCount()));
  return eig.eigenvalues();
}

// Farthest particle centre from the centroid, m.
double farthest(const FluidWorld& w) {
  const Vec3 c = centroid(w);
  double d = 0;
  for (const Vec3& p : w.positions()) d = std::max(d, double((p - c).norm()));
  return d;
}

TEST(SurfaceTensionAkinci2013, ABlockOfFluidInZeroGravityBecomesASphereOfItsVolume) {
  // A 2:1:1 block (a cube's moments are all equal, a sphere's too): its
  // least-to-largest moment ratio starts at 0.4 and a sphere's is 1. What is
  // left of the l = 2 oscillation at t decays as exp(−5νt/R²) (Lamb), to
  // 0.15 of the start's 0.6 by 0.6 s at ν = 10⁻⁴ m²/s, R = 12.5 mm.
  constexpr double kRatioTolerance = 0.1;
  constexpr double kDuration = 0.6, kNu = 1e-4;
  for (const double gamma : {1.0, 0.0}) {
    auto w = test::createWorld(zeroGravity(gamma, kNu));
    ASSERT_TRUE(w);
    w->addBlock(Vec3(-0.016f, -0.008f, -0.008f), Vec3(0.016f, 0.008f, 0.008f), Vec3::Zero());
    const double n = double(w->particleCount());
    // The sphere of the particles' volume n (2r)³; its outermost centres lie
    // within a diameter of its surface.
    const double R = std::cbrt(3 * n * std::pow(2 * kRadius, 3) / (4 * std::numbers::pi));
    const Eigen::Vector3d m0 = principalMoments(*w);
    const double far0 = farthest(*w);
    while (w->time() < kDuration) (void)w->step({.threads = 2});
    const Eigen::Vector3d m = principalMoments(*w);
    std::printf(
        "[ measured ] gamma = %g: moment ratio %.3f -> %.3f, farthest %.4f m -> %.4f m "
        "(sphere %.4f m)\n",
        gamma, m0[0] / m0[2], m[0] / m[2], far0, farthest(*w), R);
    if (gamma > 0) {
      EXPECT_NEAR(m[0] / m[2], 1, kRatioTolerance);
      EXPECT_LE(farthest(*w), R);
      EXPECT_GE(farthest(*w), R - 4 * kRadius);
    } else {
      EXPECT_NEAR(m[0] / m[2], m0[0] / m0[2], 0.01)
          << "without surface tension a block at rest stays";
    }
  }
}

// Contact radius of a droplet on the plate y = 0: the farthest centre from
// the droplet's vertical axis among the particles of the layer touching the
// plate (centres below 3r), m; 0 when none touches.
double contactRadius(const FluidWorld& w) {
  const Vec3 c = centroid(w);
  double radius = 0;
  for (const Vec3& p : w.positions())
    if (double(p.y()) < 3 * kRadius)
      radius = std::max(radius, std::hypot(double(p.x() - c.x()), double(p.z() - c.z())));
  return radius;
}

// A droplet of radius R resting on a plate of adhesion β for `duration` s;
// its contact radius, m.
double spreadOnPlate(double beta, double R, double duration) {
  auto w = test::createWorld(zeroGravity(1, 1e-3));
  if (!w) return -1;
  BoundaryDef plate;
  plate.localPoints = sampleContainerWalls({Vec3(-0.03f, 0, -0.03f), Vec3(0.03f, 0.04f, 0.03f)},
                                           Real(kRadius), kFaceYMin);
  plate.reportLoad = false;
  plate.adhesion = Real(beta);
  if (w->addBoundary(plate).isNull()) return -1;
  addDroplet(*w, Vec3(0, Real(R), 0), R);
  while (w->time() < duration) (void)w->step({.threads = 2});
  return contactRadius(*w);
}

TEST(Adhesion, ADropletSpreadsMoreOnAPlateWithMoreAdhesionAndBeadsWithNone) {
  // Without gravity and adhesion nothing holds the droplet to the plate: it
  // keeps a sphere's point contact, well inside the contact radius
  // √(R² − (R − 2r)²) of a sphere cut one diameter deep. Adhesion pulls it
  // on: Young's cos θ = (σ_SG − σ_SL)/σ grows with β, so does the contact.
  const double R = 0.008;
  const double bead = std::sqrt(R * R - (R - 2 * kRadius) * (R - 2 * kRadius));
  double previous = -1;
  for (const double beta : {0.0, 20.0, 60.0, 180.0}) {
    const double contact = spreadOnPlate(beta, R, 0.3);
    std::printf("[ measured ] beta = %g: contact radius %.4f m (droplet %.4f m)\n", beta, contact,
                R);
    if (beta == 0) {
      EXPECT_LT(contact, bead) << "no adhesion: the droplet beads";
    }
    EXPECT_GT(contact, previous) << "beta = " << beta;
    previous = contact;
  }
  EXPECT_GT(previous, R) << "the strongest adhesion spreads the droplet past its own radius";
}

TEST(SurfaceTensionAkinci2013, IsBitIdenticalWhateverTheThreadCount) {
  std::vector<std::vector<Vec3>> runs;
  for (const int threads : {1, 3}) {
    auto w = test::createWorld(zeroGravity(1, 1e-4));
    ASSERT_TRUE(w);
    BoundaryDef plate;
    plate.localPoints = sampleContainerWalls({Vec3(-0.02f, 0, -0.02f), Vec3(0.02f, 0.04f, 0.02f)},
                                             Real(kRadius), kFaceYMin);
    plate.adhesion = 50;
    ASSERT_FALSE(w->addBoundary(plate).isNull());
    addDroplet(*w, Vec3(0, Real(0.007), 0), 0.007);
    for (int k = 0; k < 20; ++k) (void)w->step({.threads = threads});
    runs.emplace_back(w->positions().begin(), w->positions().end());
  }
  ASSERT_EQ(runs[0].size(), runs[1].size());
  EXPECT_EQ(std::memcmp(runs[0].data(), runs[1].data(), runs[0].size() * sizeof(Vec3)), 0);
}

TEST(SurfaceTensionAkinci2013, RefusesUnknownModelsAndNegativeAdhesion) {
  FluidDef def = zeroGravity(1, 0);
  def.surfaceTensionModel = "akinci2014";
  const auto made = FluidWorld::create(def);
  ASSERT_FALSE(made);
  EXPECT_NE(made.error().find("surface_tension_model: unknown surface tension model "
                              "\"akinci2014\" (available: becker2007, akinci2013)"),
            std::string::npos)
      << made.error();
  auto w = test::createWorld(zeroGravity(1, 0));
  ASSERT_TRUE(w);
  BoundaryDef plate;
  plate.localPoints = {Vec3::Zero()};
  plate.adhesion = -1;
  EXPECT_TRUE(w->addBoundary(plate).isNull());
  plate.adhesion = std::numeric_limits<Real>::quiet_NaN();
  EXPECT_TRUE(w->addBoundary(plate).isNull());
  plate.adhesion = 1;
  const BoundaryId id = w->addBoundary(plate);
  ASSERT_FALSE(id.isNull());
  EXPECT_FALSE(w->setAdhesion(id, -1));
  EXPECT_TRUE(w->setAdhesion(id, 2));
  EXPECT_EQ(akinci2013SurfaceTension(FluidDef{}), 0) << "becker2007 has no σ of its own here";
}
}  // namespace
}  // namespace flotsam
