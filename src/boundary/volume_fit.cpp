// Boundary volumes fitted to the fluid a solid displaces (boundary.h,
// fitBoundaryVolumes): a nonnegative least-squares fit by cyclic coordinate
// descent, started from the Akinci volumes and drawn back to them where the
// probes say little.
#include "../kernels/sph_kernels.h"
#include "../neighbors/neighbor_search.h"
#include "akinci2012.h"

#include <flotsam/boundary.h>

#include <algorithm>
#include <cmath>

namespace flotsam {
namespace {

Aabb boundsOf(std::span<const Vec3> a, std::span<const Vec3> b) {
  const Vec3 first = a.empty() ? b[0] : a[0];
  Aabb box{first, first};
  for (const auto pts : {a, b})
    for (const Vec3& p : pts) {
      box.lo = box.lo.cwiseMin(p);
      box.hi = box.hi.cwiseMax(p);
    }
  return box;
}

}  // namespace

std::vector<Real> fitBoundaryVolumes(std::span<const Vec3> samples,
                                     std::span<const RestLattice> lattices, Real cellVolume,
                                     KernelType kernel, Real support) {
  std::vector<Real> start = akinciVolumes(samples, kernel, support, Parallel());
  // Column b of the system: the probes sample b reaches and its gradient at
  // each, ∇W(q − x_b), the probes of all lattices numbered in turn. Doubles:
  // the sums are over many small terms.
  struct Entry {
    std::uint32_t probe;
    Eigen::Vector3d g;
  };
  std::vector<std::vector<Entry>> column(samples.size());
  std::vector<Eigen::Vector3d> residual;
  visitKernel(kernel, support, [&](const auto& K) {
    const Real r2 = support * support;
    for (const RestLattice& lattice : lattices) {
      const std::span<const Vec3> probes = lattice.probes, inside = lattice.inside;
      if (probes.empty()) continue;
      const std::size_t first = residual.size();
      residual.resize(first + probes.size(), Eigen::Vector3d::Zero());
      if (!inside.empty()) {
        UniformGrid grid;
        grid.build(inside, support, boundsOf(inside, probes), false);
        for (std::size_t q = 0; q < probes.size(); ++q)
          grid.forEachCandidate(probes[q], [&](std::uint32_t y) {
            const Vec3 d = probes[q] - inside[y];
            const Real d2 = d.squaredNorm();
            if (d2 < r2)
              residual[first + q] +=
                  double(cellVolume) * K.gradW(d, std::sqrt(d2)).template cast<double>();
          });
      }
      if (samples.empty()) continue;
      UniformGrid probeGrid;
      probeGrid.build(probes, support, boundsOf(samples, probes), false);
      for (std::size_t b = 0; b < samples.size(); ++b)
        probeGrid.forEachCandidate(samples[b], [&](std::uint32_t q) {
          const Vec3 d = probes[q] - samples[b];
          const Real d2 = d.squaredNorm();
          if (d2 < r2 && d2 > 0)
            column[b].push_back(
                {std::uint32_t(first + q), K.gradW(d, std::sqrt(d2)).template cast<double>()});
        });
    }
  });
  if (residual.empty()) return start;
  // Candidates come in grid order; sort each column by probe so that the
  // sums below do not depend on how the grid visits cells.
  for (auto& c : column)
    std::sort(c.begin(), c.end(), [](const Entry& a, const Entry& b) { return a.probe < b.probe; });
  std::vector<double> volume(start.begin(), start.end()), diagonal(samples.size(), 0);
  for (std::size_t b = 0; b < samples.size(); ++b) {
    for (const Entry& e : column[b]) residual[e.probe] -= volume[b] * e.g;
    for (const Entry& e : column[b]) diagonal[b] += e.g.squaredNorm();
  }
  // Minimise Σ_q |r_q|² + Σ_b λ_b (V_b − V0_b)², V_b ≥ floor: λ_b a small
  // fraction of the sample's own weight keeps the samples the probes barely
  // see at their Akinci volumes.
  constexpr double kPull = 1e-3;   // λ_b / Σ_q |∇W_qb|²
  constexpr double kFloor = 0.05;  // V_b ≥ kFloor · V0_b: volumes stay positive
  constexpr int kSweeps = 300;     // measured: the residual settles within 100
  for (int sweep = 0; sweep < kSweeps; ++sweep)
    for (std::size_t b = 0; b < samples.size(); ++b) {
      if (diagonal[b] <= 0) continue;
      double dot = 0;
      for (const Entry& e : column[b]) dot += e.g.dot(residual[e.probe]);
      const double lambda = kPull * diagonal[b];
      const double target =
          (dot + diagonal[b] * volume[b] + lambda * double(start[b])) / (diagonal[b] + lambda);
      const double next = std::max(target, kFloor * double(start[b]));
      const double delta = next - volume[b];
      if (delta == 0) continue;
      for (const Entry& e : column[b]) residual[e.probe] -= delta * e.g;
      volume[b] = next;
    }
  for (std::size_t b = 0; b < samples.size(); ++b) start[b] = Real(volume[b]);
  return start;
}

}  // namespace flotsam
