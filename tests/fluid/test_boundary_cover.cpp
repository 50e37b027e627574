// A container's samples covered by a body held still against it leave the
// step (boundary/boundary_sets.h, hideCoveredStaticSamples), against a
// brute-force count of the covered samples: those within 2.5r of one of the
// body's samples and with no fluid particle within 2.5r.
#include "fluid_test_util.h"

#include <flotsam/boundary.h>
#include <flotsam/fluid_world.h>
#include <flotsam/sampling.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cstddef>
#include <cstdio>
#include <limits>
#include <vector>

namespace flotsam {
namespace {

constexpr Real kR = Real(0.01);
const Aabb kInner{Vec3::Zero(), Vec3::Constant(Real(0.2))};
// The body: a 0.06 m cube in the corner at the origin, flush with the floor
// and two walls; its samples two layers at r and 2r inside its faces.
const Aabb kBody{Vec3::Zero(), Vec3::Constant(Real(0.06))};

Vec3 centre() { return (kBody.lo + kBody.hi) / 2; }

std::vector<Vec3> bodySamples() {
  const Vec3 c = centre();
  std::vector<Vec3> local;
  for (const Real depth : {kR, 2 * kR}) {
    const Aabb layer{kBody.lo + Vec3::Constant(depth) - c, kBody.hi - Vec3::Constant(depth) - c};
    const std::vector<Vec3> p = sampleBoxSurface(layer, 2 * kR, kAllFaces);
    local.insert(local.end(), p.begin(), p.end());
  }
  return local;
}

struct Gathered {
  std::size_t samples = 0;  // boundary samples in the first step
  std::vector<Vec3> fluid;  // the particles at the start of the step
};

// One step of a container with water beside the body; the body held still
// or moving at 1 mm/s (`moving`). With `then`, that step has the body held
// still and a second one follows with the body at `then` (held still or
// moving as asked): the samples it covered at first must come back.
Gathered firstStep(bool moving, const Vec3* then = nullptr) {
  FluidDef def;
  def.particleRadius = kR;
  def.solver = "wcsph";
  auto world = test::createWorld(def);
  Gathered out;
  if (!world) return out;
  test::addContainer(*world, kInner, kAllFaces & ~kFaceYMax);
  world->addBlock(kInner.lo, Vec3(kInner.hi.x(), Real(0.1), kInner.hi.z()), Vec3::Zero(),
                  [](const Vec3& p) {
                    // The lattice point r from the body's faces is kept, as
                    // settled water would lie.
                    return (p - p.cwiseMax(kBody.lo).cwiseMin(kBody.hi)).norm() > kR / 2;
                  });
  BoundaryDef body;
  body.localPoints = bodySamples();
  body.motion = BoundaryMotion::Rigid;
  body.translation = centre();
  const BoundaryId id = world->addBoundary(body);
  RigidState state;
  state.translation = centre();
  if (moving && !then) state.linearVelocity = Vec3(0, 0, Real(0.001));
  EXPECT_TRUE(world->setRigidState(id, state));
  StepContext ctx;
  ctx.threads = 1;
  if (then) {
    (void)world->step(ctx);
    state.translation = *then;
    if (moving) state.linearVelocity = Vec3(0, 0, Real(0.001));
    EXPECT_TRUE(world->setRigidState(id, state));
  }
  const auto x = world->positions();
  out.fluid.assign(x.begin(), x.end());
  out.samples = world->step(ctx).activeBoundaryParticles;
  return out;
}

// The covered samples of the container with the body's samples at
// `bodyWorld` and the fluid at `fluid`: all of them, and those within the
// support of the fluid (see the test below).
struct Covered {
  std::size_t all = 0, nearFluid = 0;
};
Covered coveredSamples(const std::vector<Vec3>& bodyWorld, const std::vector<Vec3>& fluid) {
  const Real contact = Real(2.5) * kR, support = 4 * kR;
  Covered c;
  for (const Vec3& w : sampleContainerWalls(kInner, kR, kAllFaces & ~kFaceYMax)) {
    bool near = false;
    for (const Vec3& b : bodyWorld) near = near || (b - w).norm() < contact;
    if (!near) continue;
    Real closest = std::numeric_limits<Real>::max();
    for (const Vec3& p : fluid) closest = std::min(closest, (p - w).norm());
    if (closest < contact) continue;  // touched: kept
    ++c.all;
    if (closest < support) ++c.nearFluid;
  }
  return c;
}

// Truth: the brute-force count. A sample within the support (4r) of a fluid
// particle is surely in the step; one farther away may or may not be (the
// search keeps the samples in cells next to the fluid's), so the covered
// samples that leave lie between the covered ones within 4r of the fluid
// and all covered ones.
TEST(CoveredWalls, LeaveTheStepWhereABodyHeldStillLiesAgainstThem) {
  const Gathered held = firstStep(false);
  const Gathered moving = firstStep(true);
  ASSERT_GT(moving.samples, 0u);
  std::vector<Vec3> bodyWorld = bodySamples();
  for (Vec3& p : bodyWorld) p += centre();
  const Covered c = coveredSamples(bodyWorld, held.fluid);
  const std::size_t covered = c.all, coveredNearFluid = c.nearFluid;
  ASSERT_GT(coveredNearFluid, 0u) << "the scene must put covered samples within the fluid's reach";
  const std::size_t left = moving.samples - held.samples;
  EXPECT_GE(left, coveredNearFluid);
  EXPECT_LE(left, covered);
  std::printf(
      "[ measured ] samples in the step: %zu moving, %zu held still (%zu left out; covered %zu, "
      "%zu of them within the support of the fluid)\n",
      moving.samples, held.samples, left, covered, coveredNearFluid);
}

// A body held still that is then set down elsewhere, still held: the
// samples it covers are those of its new place, not the old one's (the
// cover is kept from step to step while the body stays put). Moved off the
// wall at x = 0 and along the floor, so that the x wall's samples it
// covered come back and the floor's under its new place leave.
TEST(CoveredWalls, FollowABodyHeldStillThatIsSetDownElsewhere) {
  const Vec3 there = centre() + Vec3(Real(0.05), 0, 0);
  const Gathered held = firstStep(false, &there);
  const Gathered moving = firstStep(true, &there);
  ASSERT_EQ(held.fluid.size(), moving.fluid.size());
  std::vector<Vec3> bodyWorld = bodySamples();
  for (Vec3& p : bodyWorld) p += there;
  const Covered c = coveredSamples(bodyWorld, held.fluid);
  ASSERT_GT(c.nearFluid, 0u);
  const std::size_t left = moving.samples - held.samples;
  EXPECT_GE(left, c.nearFluid);
  EXPECT_LE(left, c.all);
  std::printf(
      "[ measured ] set down elsewhere: %zu left out; covered %zu, %zu within the support\n", left,
      c.all, c.nearFluid);
}

}  // namespace
}  // namespace flotsam
