#include <flotsam/neighbor_search.h>

#include <algorithm>
#include <cmath>
#include <numeric>

#include <omp.h>

namespace flotsam {

void UniformGrid::build(std::span<const Vec3> points, Real radius, const Aabb& region,
                        bool skipOutside, std::size_t maxCells) {
  constexpr double kCellMargin = 1e-6;
  m_origin = region.lo.cast<double>();
  const Eigen::Vector3d extent =
      (region.hi.cast<double>() - m_origin).cwiseMax(Eigen::Vector3d::Zero());
  // Widen the cells until the grid fits in maxCells; wider cells stay correct.
  double cell = double(radius) * (1 + kCellMargin);
  for (;;) {
    std::size_t total = 1;
    for (int a = 0; a < 3; ++a) {
      m_dims[a] = std::max(1, int(std::floor(extent[a] / cell)) + 1);
      total *= std::size_t(m_dims[a]);
    }
    if (total <= maxCells) break;
    cell *= 1.25;
  }
  m_invCell = Eigen::Vector3d::Constant(1 / cell);
  const std::size_t cells = std::size_t(m_dims[0]) * m_dims[1] * m_dims[2];

  const Aabb inside = region;
  m_cellOfPoint.resize(points.size());
  m_cellStart.assign(cells + 1, 0);
  std::uint32_t kept = 0;
  constexpr std::uint32_t kSkipped = ~0u;
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (skipOutside && !inside.contains(points[i])) {
      m_cellOfPoint[i] = kSkipped;
      continue;
    }
    int c[3];
    cellOf(points[i], c);
    const std::uint32_t cellIndex =
        std::uint32_t((std::size_t(c[2]) * m_dims[1] + c[1]) * m_dims[0] + c[0]);
    m_cellOfPoint[i] = cellIndex;
    ++m_cellStart[cellIndex + 1];
    ++kept;
  }
  std::partial_sum(m_cellStart.begin(), m_cellStart.end(), m_cellStart.begin());
  // Stable scatter: within a cell, points keep index order (determinism).
  m_sorted.resize(kept);
  m_sortedPoints.resize(kept);
  m_cursor.assign(m_cellStart.begin(), m_cellStart.end() - 1);
  for (std::size_t i = 0; i < points.size(); ++i)
    if (m_cellOfPoint[i] != kSkipped) {
      const std::uint32_t slot = m_cursor[m_cellOfPoint[i]]++;
      m_sorted[slot] = std::uint32_t(i);
      m_sortedPoints[slot] = points[i];
    }
}

void UniformGrid::cellOf(const Vec3& x, int c[3]) const {
  for (int a = 0; a < 3; ++a) {
    const double f = (double(x[a]) - m_origin[a]) * m_invCell[a];
    // NaN compares false everywhere and lands in cell 0.
    int i = f >= 0 ? (f < double(m_dims[a]) ? int(f) : m_dims[a] - 1) : 0;
    c[a] = i;
  }
}

void buildNeighborLists(const UniformGrid& grid, std::span<const Vec3> points,
                        std::span<const Vec3> queries, Real radius, bool excludeSelf,
                        NeighborLists& out, int threads) {
  (void)points;  // the grid holds its own copy, in cell order
  const std::size_t n = queries.size();
  const Real r2 = radius * radius;
  out.offsets.resize(n + 1);
  out.offsets[0] = 0;
  const int nthreads = threads > 0 ? threads : omp_get_max_threads();
  out.threadScratch.resize(std::size_t(std::max(1, nthreads)));
  // One pass: each thread appends the lists of its contiguous block of
  // queries to its own buffer, then copies the buffer to its place. The
  // lists and their order are those of a serial search whatever the thread
  // count. The append is branch-free (the slot is written, and kept only if
  // the candidate is within the radius): about one candidate in five is a
  // neighbour, a branch on it is a coin toss for the predictor.
#pragma omp parallel num_threads(nthreads) if (nthreads != 1)
  {
    const std::size_t t = std::size_t(omp_get_thread_num());
    const std::size_t teams = std::size_t(omp_get_num_threads());
    const std::size_t i0 = n * t / teams, i1 = n * (t + 1) / teams;
    std::vector<std::uint32_t>& buffer = out.threadScratch[t];
    std::size_t used = 0;
    for (std::size_t i = i0; i < i1; ++i) {
      const Vec3 xi = queries[i];
      const std::uint32_t self = excludeSelf ? std::uint32_t(i) : ~0u;
      const std::size_t first = used;
      grid.forEachCandidateRun(xi, [&](std::uint32_t begin, std::uint32_t end) {
        if (buffer.size() < used + (end - begin)) buffer.resize(2 * (used + (end - begin)));
        std::uint32_t* dst = buffer.data() + used;
        std::size_t kept = 0;
        for (std::uint32_t s = begin; s < end; ++s) {
          const std::uint32_t j = grid.sortedIndex(s);
          const Vec3 d = grid.sortedPoint(s) - xi;
          dst[kept] = j;
          kept += (d.squaredNorm() < r2) & (j != self);
        }
        used += kept;
      });
      out.offsets[i + 1] = std::uint32_t(used - first);
    }
#pragma omp barrier
#pragma omp single
    {
      for (std::size_t i = 0; i < n; ++i) out.offsets[i + 1] += out.offsets[i];
      out.indices.resize(out.offsets[n]);
    }
    std::copy(buffer.begin(), buffer.begin() + std::ptrdiff_t(used),
              out.indices.begin() + std::ptrdiff_t(out.offsets[i0]));
  }
}

namespace {
// Spreads the low 21 bits of v so that two zero bits follow each one.
std::uint64_t spreadBits(std::uint64_t v) {
  v &= 0x1fffff;
  v = (v | v << 32) & 0x1f00000000ffffULL;
  v = (v | v << 16) & 0x1f0000ff0000ffULL;
  v = (v | v << 8) & 0x100f00f00f00f00fULL;
  v = (v | v << 4) & 0x10c30c30c30c30c3ULL;
  v = (v | v << 2) & 0x1249249249249249ULL;
  return v;
}
}  // namespace

std::vector<std::uint32_t> zOrderPermutation(std::span<const Vec3> points, Real cellSize) {
  const std::size_t n = points.size();
  std::vector<std::uint32_t> perm(n);
  std::iota(perm.begin(), perm.end(), 0u);
  if (n == 0) return perm;
  Vec3 lo = points[0];
  for (const Vec3& p : points)
    if (p.allFinite()) lo = lo.cwiseMin(p);
  if (!lo.allFinite()) lo.setZero();
  std::vector<std::uint64_t> key(n);
  const Real inv = Real(1) / cellSize;
  for (std::size_t i = 0; i < n; ++i) {
    std::uint64_t c[3];
    for (int a = 0; a < 3; ++a) {
      const Real f = (points[i][a] - lo[a]) * inv;
      c[a] = f >= 0 && f < Real(0x1fffff) ? std::uint64_t(f) : 0x1fffff;
    }
    key[i] = spreadBits(c[0]) | spreadBits(c[1]) << 1 | spreadBits(c[2]) << 2;
  }
  std::stable_sort(perm.begin(), perm.end(),
                   [&](std::uint32_t a, std::uint32_t b) { return key[a] < key[b]; });
  return perm;
}

}  // namespace flotsam
