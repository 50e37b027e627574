// Queries of the fluid between steps (fluid_query.h). The index bins the
// particles into vertical columns of the support's width, each column's
// particles sorted by height: a column search reads 3 × 3 columns, a point
// query the slice of them within 4r in height. Serial by design: a query
// is a few hundred kernel evaluations, far below a parallel region's cost.
#include <flotsam/fluid_query.h>
#include <flotsam/fluid_world.h>

#include "kernels/sph_kernels.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <mutex>
#include <numeric>
#include <shared_mutex>
#include <thread>
#include <unordered_map>

namespace flotsam {

namespace {

// The crossing that marks the surface: half the fluid fraction of the bulk.
constexpr Real kSurfaceFraction = Real(0.5);
// Column search steps and the bisection's stop, in particle radii: φ varies
// over the support (4r), so r/2 steps cannot jump over a crossing.
constexpr Real kSearchStep = Real(0.5);
constexpr Real kBisectionStop = Real(1e-3);

std::uint64_t columnKey(std::int64_t a, std::int64_t b) {
  return (std::uint64_t(a) << 32) ^ (std::uint64_t(b) & 0xffffffffu);
}

}  // namespace

struct FluidQuery::Index {
  std::vector<Vec3> x, v;    // the snapshot: the query's own, so a step cannot move it
  std::vector<Real> p, rho;  // pressures (Pa) and densities (kg/m³), same snapshot
  Vec3 gravity = Vec3::Zero();
  bool refused = false;
  KernelType kernel = KernelType::CubicSpline;
  Real support = 0;  // m
  Real radius = 0;   // particle radius r, m
  Real volume = 0;   // rest volume m / ρ0, m³
  Vec3 up = Vec3::UnitY(), across1 = Vec3::UnitX(), across2 = Vec3::UnitZ();
  // Particle slots sorted by column, then by height; height[k] of order[k].
  std::vector<std::uint32_t> order;
  std::vector<Real> height;
  std::unordered_map<std::uint64_t, std::pair<std::uint32_t, std::uint32_t>> columns;

  [[nodiscard]] std::int64_t cell(Real coordinate) const {
    return std::int64_t(std::floor(double(coordinate) / double(support)));
  }

  // Calls f(slot) for every particle in the 3 × 3 columns around `p` whose
  // height lies in [lo, hi].
  template <class F>
  void forEachNear(const Vec3& p, Real lo, Real hi, F&& f) const {
    const std::int64_t a = cell(across1.dot(p)), b = cell(across2.dot(p));
    for (std::int64_t da = -1; da <= 1; ++da)
      for (std::int64_t db = -1; db <= 1; ++db) {
        const auto it = columns.find(columnKey(a + da, b + db));
        if (it == columns.end()) continue;
        const auto [begin, end] = it->second;
        const auto first = std::lower_bound(height.begin() + begin, height.begin() + end, lo);
        for (auto k = std::size_t(first - height.begin()); k < end && height[k] <= hi; ++k)
          f(order[k]);
      }
  }

  [[nodiscard]] Real fraction(const Vec3& p) const {
    const Real u = up.dot(p);
    return visitKernel(kernel, support, [&](const auto& W) {
      Real sum = 0;
      forEachNear(p, u - support, u + support, [&](std::uint32_t j) {
        const Real d = (p - x[j]).norm();
        if (d < support) sum += W.W(d);
      });
      return volume * sum;
    });
  }
};

FluidQuery::FluidQuery(const FluidWorld& world, PressureReading reading)
    : m_index(std::make_unique<Index>()) {
  Index& s = *m_index;
  {
    // The thread holding queries off (FluidWorld::holdQueriesOff) reads its
    // own state between its changes, without the lock it already has.
    const bool holder = world.m_holder.load() == std::this_thread::get_id();
    std::shared_lock notStepping(world.m_stepping, std::defer_lock);
    if (!holder && !notStepping.try_lock()) {
      s.refused = true;  // a step runs on another thread: nothing to copy
      return;
    }
    s.x.assign(world.positions().begin(), world.positions().end());
    s.v.assign(world.velocities().begin(), world.velocities().end());
    if (reading == PressureReading::Averaged)
      s.p = world.averagedPressures();
    else
      s.p.assign(world.pressures().begin(), world.pressures().end());
    s.rho.assign(world.densities().begin(), world.densities().end());
    s.gravity = world.def().gravity;
    s.kernel = world.def().kernel;
    s.support = world.supportRadius();
    s.radius = world.def().particleRadius;
    s.volume = world.particleMass() / world.def().restDensity;
    const Vec3 g = world.def().gravity;
    if (g.norm() > 0) s.up = -g.normalized();
  }
  // The horizontal axes: x and z themselves for gravity along y, so that
  // a column at (x, z) is binned without rounding.
  const Vec3 helper = std::abs(s.up.z()) < Real(0.9) ? Vec3::UnitZ() : Vec3::UnitX();
  s.across1 = s.up.cross(helper).normalized();
  s.across2 = s.across1.cross(s.up);
  const std::size_t n = s.x.size();
  std::vector<std::uint64_t> key(n);
  for (std::size_t i = 0; i < n; ++i)
    key[i] = columnKey(s.cell(s.across1.dot(s.x[i])), s.cell(s.across2.dot(s.x[i])));
  s.order.resize(n);
  std::iota(s.order.begin(), s.order.end(), std::uint32_t(0));
  std::sort(s.order.begin(), s.order.end(), [&](std::uint32_t a, std::uint32_t b) {
    if (key[a] != key[b]) return key[a] < key[b];
    const Real ua = s.up.dot(s.x[a]), ub = s.up.dot(s.x[b]);
    return ua != ub ? ua < ub : a < b;
  });
  s.height.resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    s.height[k] = s.up.dot(s.x[s.order[k]]);
    const std::uint64_t c = key[s.order[k]];
    auto [it, inserted] = s.columns.try_emplace(c, std::uint32_t(k), std::uint32_t(k + 1));
    if (!inserted) it->second.second = std::uint32_t(k + 1);
  }
}

FluidQuery::~FluidQuery() = default;
FluidQuery::FluidQuery(FluidQuery&&) noexcept = default;
FluidQuery& FluidQuery::operator=(FluidQuery&&) noexcept = default;

bool FluidQuery::refused() const { return m_index->refused; }

// A refused query holds nothing (and no support radius to bin by).
Real FluidQuery::fluidFraction(const Vec3& x) const {
  return m_index->refused ? 0 : m_index->fraction(x);
}

std::optional<Real> FluidQuery::surfaceHeight(const Vec3& at) const {
  const Index& s = *m_index;
  if (s.refused) return std::nullopt;
  // The column's particles: its highest and lowest within 4r across.
  const Vec3 base = at - s.up * s.up.dot(at);
  Real top = std::numeric_limits<Real>::lowest(), bottom = std::numeric_limits<Real>::max();
  s.forEachNear(base, std::numeric_limits<Real>::lowest(), std::numeric_limits<Real>::max(),
                [&](std::uint32_t j) {
                  const Vec3 d = s.x[j] - base;
                  if ((d - s.up * s.up.dot(d)).norm() >= s.support) return;
                  top = std::max(top, s.up.dot(s.x[j]));
                  bottom = std::min(bottom, s.up.dot(s.x[j]));
                });
  if (top < bottom) return std::nullopt;
  // Down from where φ = 0 (4r above the top) to 4r below the lowest.
  const Real step = kSearchStep * s.radius;
  Real above = top + s.support;
  for (Real u = above - step; u >= bottom - s.support; u -= step) {
    if (s.fraction(base + u * s.up) >= kSurfaceFraction) {
      Real lo = u, hi = above;  // φ(lo) ≥ 1/2 > φ(hi)
      while (hi - lo > kBisectionStop * s.radius) {
        const Real mid = (lo + hi) / 2;
        (s.fraction(base + mid * s.up) >= kSurfaceFraction ? lo : hi) = mid;
      }
      return (lo + hi) / 2;
    }
    above = u;
  }
  return std::nullopt;
}

std::optional<Vec3> FluidQuery::velocity(const Vec3& p) const {
  const Index& s = *m_index;
  if (s.refused) return std::nullopt;
  const Real u = s.up.dot(p);
  return visitKernel(s.kernel, s.support, [&](const auto& W) -> std::optional<Vec3> {
    Vec3 sum = Vec3::Zero();
    Real weight = 0;
    s.forEachNear(p, u - s.support, u + s.support, [&](std::uint32_t j) {
      const Real d = (p - s.x[j]).norm();
      if (!(d < s.support)) return;
      const Real w = W.W(d);
      sum += w * s.v[j];
      weight += w;
    });
    if (!(weight > 0)) return std::nullopt;
    return Vec3(sum / weight);
  });
}

std::optional<Real> FluidQuery::pressure(const Vec3& at) const {
  const Index& s = *m_index;
  if (s.refused || s.p.size() != s.x.size() || s.rho.size() != s.x.size()) return std::nullopt;
  const Real u = s.up.dot(at);
  return visitKernel(s.kernel, s.support, [&](const auto& W) -> std::optional<Real> {
    Real sum = 0, weight = 0;
    s.forEachNear(at, u - s.support, u + s.support, [&](std::uint32_t j) {
      const Real d = (at - s.x[j]).norm();
      if (!(d < s.support)) return;
      const Real w = W.W(d);
      // Each particle's pressure carried to `at` along the hydrostatic
      // gradient ρ g (Adami et al. 2012's wall pressure), clipped at zero
      // where that puts `at` above the water's surface, as the solvers clip
      // a wall pair (solvers/wall_pressure.h): the fluid never pulls, and a
      // probe in the air over the water read −700 Pa.
      sum += w * std::max(Real(0), s.p[j] + s.rho[j] * s.gravity.dot(at - s.x[j]));
      weight += w;
    });
    if (!(weight > 0)) return std::nullopt;
    return sum / weight;
  });
}

std::optional<Real> FluidQuery::waterTop(const Vec3& at) const {
  const Index& s = *m_index;
  if (s.refused) return std::nullopt;
  const Vec3 base = at - s.up * s.up.dot(at);
  const Real reach = 2 * s.radius;
  Real top = std::numeric_limits<Real>::lowest();
  bool any = false;
  s.forEachNear(base, std::numeric_limits<Real>::lowest(), std::numeric_limits<Real>::max(),
                [&](std::uint32_t j) {
                  const Vec3 d = s.x[j] - base;
                  if (!((d - s.up * s.up.dot(d)).norm() < reach)) return;
                  top = std::max(top, s.up.dot(s.x[j]));
                  any = true;
                });
  if (!any) return std::nullopt;
  return top + s.radius;
}

}  // namespace flotsam
