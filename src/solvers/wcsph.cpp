// Weakly compressible SPH (Becker & Teschner 2007) with a linear equation of
// state, p_i = κ max(0, ρ_i − ρ0): clamping at zero keeps the free surface
// from pulling particles together (tensile instability). Pressure
// acceleration in the symmetric form that conserves linear momentum (Monaghan
// 1992, eq. 3.3):
//   a_i = −Σ_j m (p_i/ρ_i² + p_j/ρ_j²) ∇W_ij
// and against solids (Akinci et al. 2012, eq. 10, in the symmetric form with
// the sample's pressure mirrored from the fluid particle):
//   a_i −= Σ_b Ψ_b (p_i/ρ_i² + p_b/ρ_i²) ∇W_ib,
//   p_i + p_b = max(0, 2 p_i + ρ_i g·(x_b − x_i))
// (the hydrostatic extrapolation of Adami, Hu & Adams 2012, "A generalized
// wall boundary condition for SPH", JCP 231, eq. 27, without the wall's own
// acceleration). Why extrapolate: a fluid particle's centre sits about r
// outside a solid's face and its samples about r inside, so with plain
// mirroring (p_b = p_i) a submerged body feels the pressure of the particle
// layer below its bottom and above its top, a column 2r taller than the
// body: a 0.12 m box at r = 12.5 mm felt 1.2 times its Archimedes force.
// The extrapolated pair averages to the pressure at the face, and is clipped
// at zero there, where that pressure is negative (wall_pressure.h). The mirrored
// form as a whole makes a wall push back as hard as the fluid pushes on it;
// Akinci's one-sided p_i/ρ_i² gives half that, and the first layer sinks
// into the wall until compression makes up the difference.
#include "pressure_solver.h"
#include "wall_pressure.h"

#include "../sleep.h"
#include "../world_state.h"

#include <cmath>
#include <limits>

namespace flotsam {

namespace {

class Wcsph final : public PressureSolver {
 public:
  void initialize(FluidWorld&, WorldState&) override {}

  int solve(FluidWorld& world, WorldState& s, double, int, const Parallel& par) override {
    const FluidDef& def = world.def();
    const Real kappa = world.stiffness();
    const Real rho0 = def.restDensity;
    const Real m = world.particleMass();
    const std::size_t n = s.x.size();
    par.forEach(n, [&](std::size_t i) { s.p[i] = std::max(Real(0), kappa * (s.rho[i] - rho0)); });
    // p/ρ² per particle, reused by every pair.
    std::vector<Real>& dp = s.scratch0;
    par.forEach(n, [&](std::size_t i) { dp[i] = s.p[i] / (s.rho[i] * s.rho[i]); });
    const bool recordPairs = s.anyLoadReported;
    const Vec3 g = def.gravity;
    {
      par.forEach(n, [&](std::size_t i) {
        // A sleeper is not integrated (sleep.h); only its pairs with a wall
        // that reports its load are needed, for that load.
        const bool asleep = isAsleep(s.asleep, i);
        if (asleep && !recordPairs) return;
        const Real dpi = dp[i];
        const Vec3 xi = s.x[i];
        Vec3 a = Vec3::Zero();
        for (std::uint32_t k = s.fluidNbrs.begin[i]; k < s.fluidNbrs.end[i] && !asleep; ++k) {
          const Vec3 xij = xi - s.x[s.fluidNbrs.indices[k]];
          a -= m * (dpi + dp[s.fluidNbrs.indices[k]]) * (xij * s.fluidGradScale[k]);
        }
        if (dpi > 0) {
          const Real rhoi = s.rho[i];
          const Real invRho2 = 1 / (rhoi * rhoi);
          const std::uint32_t begin = s.boundaryNbrs.begin[i];
          const auto list = s.boundaryNbrs.of(i);
          for (std::size_t k = 0; k < list.size(); ++k) {
            const std::uint32_t b = list[k];
            const Vec3 xib = xi - s.bx[b];
            const Real sum = hydrostaticPairPressure(g, s.p[i], rhoi, xib);
            const Vec3 ab = -s.bpsi[b] * (sum * invRho2) * (xib * s.boundaryGradScale[begin + k]);
            a += ab;
            if (recordPairs) s.boundaryPairAccel[begin + k] += ab;
          }
        }
        if (!asleep) s.a[i] += a;
      });
    }
    return 1;
  }

  // Acoustic CFL: a pressure wave crosses at most cfl particle diameters.
  [[nodiscard]] double maxTimeStep(const FluidWorld& world) const override {
    const double c = std::sqrt(double(world.stiffness()));
    if (!(c > 0)) return std::numeric_limits<double>::infinity();
    return double(world.def().cfl) * 2.0 * double(world.def().particleRadius) / c;
  }
};

}  // namespace

std::unique_ptr<PressureSolver> makeWcsph() { return std::make_unique<Wcsph>(); }

}  // namespace flotsam
