#include "neighbor_search.h"

#include "../cpu_features.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <limits>
#include <new>
#include <numeric>

namespace flotsam {

namespace {
// Cells are one search radius wide. Cells of half the radius, searched two
// deep, would cover 5³/8 ≈ 15.6 radius³ around a query instead of 27, but
// with about one particle per cell queries no longer share a cell's
// gathered candidates, and the search took twice as long
// (bench/results/2core-x86_64/NOTES.md).
// Entries per block of list storage a thread claims (64 KiB).
constexpr std::size_t kListBlock = std::size_t(1) << 14;

// Candidates of a query, coordinate by coordinate (NeighborLists::ThreadScratch),
// readable kSelectPad entries past `count`.
struct Candidates {
  const Real *x, *y, *z;
  std::size_t count;
};
constexpr std::size_t kSelectPad = 8;
constexpr std::size_t kNoSelf = ~std::size_t(0);

// Writes to keptAt the positions k of the candidates with
// (x_k − q_x)² + (y_k − q_y)² + (z_k − q_z)² < r2, summed in that order,
// in increasing order, leaving out position `self`, and to keptD2 their
// squared distances as Eigen's squaredNorm() gives them; returns how many.
// keptAt and keptD2 have room for kSelectPad entries more than the
// candidates, and d2 for the candidates' distances (used by the portable
// version).
using SelectFn = std::size_t (*)(const Candidates&, const Vec3& q, Real r2, std::size_t self,
                                 Real* d2, std::uint32_t* keptAt, Real* keptD2);

std::size_t selectPortable(const Candidates& c, const Vec3& q, Real r2, std::size_t self,
                           Real* __restrict d2, std::uint32_t* __restrict keptAt,
                           Real* __restrict keptD2) {
  const Real qx = q[0], qy = q[1], qz = q[2];
  const Real* __restrict cx = c.x;
  const Real* __restrict cy = c.y;
  const Real* __restrict cz = c.z;
  for (std::size_t k = 0; k < c.count; ++k) {
    const Real dx = cx[k] - qx, dy = cy[k] - qy, dz = cz[k] - qz;
    d2[k] = dx * dx + dy * dy + dz * dz;
  }
  // The query is moved out of reach rather than tested for below.
  if (self < c.count) d2[self] = std::numeric_limits<Real>::infinity();
  // Branch-free: the position is written and kept only within the radius
  // (about one candidate in five is a neighbour; a branch is a coin toss).
  std::size_t kept = 0;
#pragma GCC unroll 4
  for (std::size_t k = 0; k < c.count; ++k) {
    keptAt[kept] = std::uint32_t(k);
    kept += d2[k] < r2;
  }
  // Eigen sums the squares in an order of its own, which depends on the
  // scalar type and the vector unit.
  for (std::size_t e = 0; e < kept; ++e) {
    const std::uint32_t k = keptAt[e];
    keptD2[e] = (Vec3(cx[k], cy[k], cz[k]) - q).squaredNorm();
  }
  return kept;
}

#if FLOTSAM_X86_VECTOR
// For each 8-bit mask, the positions of its set bits, lowest first, one per
// 4-bit nibble (the table of a left-packing permutation).
constexpr std::array<std::uint32_t, 256> makePackTable() {
  std::array<std::uint32_t, 256> table{};
  for (std::uint32_t m = 0; m < 256; ++m) {
    std::uint32_t packed = 0, at = 0;
    for (std::uint32_t bit = 0; bit < 8; ++bit)
      if (m >> bit & 1) packed |= bit << (4 * at++);
    table[m] = packed;
  }
  return table;
}
constexpr std::array<std::uint32_t, 256> kPackTable = makePackTable();

// selectPortable eight candidates at a time: the same products and sums in
// the same order (no multiply-add), so the same candidates pass; the
// positions within the radius and their distances are packed left by a
// permutation. The kept distance is summed as Eigen's squaredNorm() sums a
// float 3-vector, x² + (y² + z²) (its unrolled reduction halves the range);
// a test holds the two to the bit.
__attribute__((target("avx2"))) std::size_t selectAvx2(const Candidates& c, const Vec3& q, Real r2,
                                                       std::size_t self, Real*,
                                                       std::uint32_t* keptAt, Real* keptD2) {
  const __m256 qx = _mm256_set1_ps(q[0]), qy = _mm256_set1_ps(q[1]), qz = _mm256_set1_ps(q[2]);
  const __m256 radius2 = _mm256_set1_ps(r2);
  const __m256i shifts = _mm256_setr_epi32(0, 4, 8, 12, 16, 20, 24, 28);
  const __m256i nibble = _mm256_set1_epi32(15);
  const __m256i eight = _mm256_set1_epi32(8);
  __m256i position = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
  std::size_t kept = 0;
  for (std::size_t k = 0; k < c.count; k += 8) {
    const __m256 dx = _mm256_sub_ps(_mm256_loadu_ps(c.x + k), qx);
    const __m256 dy = _mm256_sub_ps(_mm256_loadu_ps(c.y + k), qy);
    const __m256 dz = _mm256_sub_ps(_mm256_loadu_ps(c.z + k), qz);
    const __m256 xx = _mm256_mul_ps(dx, dx), yy = _mm256_mul_ps(dy, dy), zz = _mm256_mul_ps(dz, dz);
    const __m256 d2 = _mm256_add_ps(_mm256_add_ps(xx, yy), zz);
    const __m256 norm2 = _mm256_add_ps(xx, _mm256_add_ps(yy, zz));
    std::uint32_t mask = std::uint32_t(_mm256_movemask_ps(_mm256_cmp_ps(d2, radius2, _CMP_LT_OQ)));
    if (c.count - k < 8) mask &= (1u << (c.count - k)) - 1;  // past the candidates
    if (self - k < 8) mask &= ~(1u << (self - k));           // the query itself
    const __m256i pack = _mm256_and_si256(
        _mm256_srlv_epi32(_mm256_set1_epi32(int(kPackTable[mask])), shifts), nibble);
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(keptAt + kept),
                        _mm256_permutevar8x32_epi32(position, pack));
    _mm256_storeu_ps(keptD2 + kept, _mm256_permutevar8x32_ps(norm2, pack));
    kept += std::size_t(__builtin_popcount(mask));
    position = _mm256_add_epi32(position, eight);
  }
  return kept;
}
#endif

// The AVX2 version where the processor has AVX2 (float builds on x86-64),
// chosen once; the portable one elsewhere, or while a test asks for it.
SelectFn selectFunction() {
#if FLOTSAM_X86_VECTOR
  if (useVectorPaths()) return &selectAvx2;
#endif
  return &selectPortable;
}
}  // namespace

void UniformGrid::build(std::span<const Vec3> points, Real radius, const Aabb& region,
                        bool skipOutside, std::size_t maxCells, const Parallel& par) {
  constexpr double kCellMargin = 1e-6;
  // Widen the cells until the grid fits in maxCells; wider cells stay correct.
  // The origin sits on a multiple of the cell size below region.lo: cells
  // are fixed in space as the region moves from step to step, so particles
  // put in the order of one step's cells (FluidWorld::reorder) keep sharing
  // cells at the next steps.
  double cell = double(radius) * (1 + kCellMargin);
  for (;;) {
    m_origin = (region.lo.cast<double>() / cell).array().floor().matrix() * cell;
    if (!m_origin.allFinite()) m_origin = region.lo.cast<double>();
    const Eigen::Vector3d extent =
        (region.hi.cast<double>() - m_origin).cwiseMax(Eigen::Vector3d::Zero());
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
  constexpr std::uint32_t kSkipped = kNotInGrid;
  // The cells in parallel (the double arithmetic is most of the work), the
  // counts and the scatter in order.
  par.forEach(points.size(), [&](std::size_t i) {
    if (skipOutside && !inside.contains(points[i])) {
      m_cellOfPoint[i] = kSkipped;
      return;
    }
    int c[3];
    cellOf(points[i], c);
    m_cellOfPoint[i] = std::uint32_t((std::size_t(c[2]) * m_dims[1] + c[1]) * m_dims[0] + c[0]);
  });
  std::uint32_t kept = 0;
  for (std::size_t i = 0; i < points.size(); ++i)
    if (m_cellOfPoint[i] != kSkipped) {
      ++m_cellStart[m_cellOfPoint[i] + 1];
      ++kept;
    }
  std::partial_sum(m_cellStart.begin(), m_cellStart.end(), m_cellStart.begin());
  // Stable scatter: within a cell, points keep index order (determinism).
  m_sorted.resize(kept);
  m_sortedPoints.resize(kept);
  m_slotOfPoint.assign(points.size(), kSkipped);
  m_cursor.assign(m_cellStart.begin(), m_cellStart.end() - 1);
  for (std::size_t i = 0; i < points.size(); ++i)
    if (m_cellOfPoint[i] != kSkipped) {
      const std::uint32_t slot = m_cursor[m_cellOfPoint[i]]++;
      m_sorted[slot] = std::uint32_t(i);
      m_slotOfPoint[i] = slot;
      m_sortedPoints[slot] = points[i];
    }
}

bool searchHasVectorPath() { return cpuHasAvx2(); }

void UniformGrid::markNeighborhoods(std::vector<std::uint8_t>& near) const {
  const std::size_t nx = std::size_t(m_dims[0]), ny = std::size_t(m_dims[1]),
                    nz = std::size_t(m_dims[2]);
  const std::size_t cells = nx * ny * nz;
  near.resize(cells);
  std::vector<std::uint8_t> scratch(cells);
  std::uint8_t* const a = scratch.data();
  std::uint8_t* const b = near.data();
  // Occupied cells into a, then grown by one cell along x (a to b), y (b to
  // a) and z (a to b, which is `near`): a 3×3×3 box is separable. Rows along x and whole
  // rows of cells along y and z are combined with their neighbours in
  // straight loops the compiler vectorises.
  for (std::size_t c = 0; c < cells; ++c) a[c] = m_cellStart[c + 1] > m_cellStart[c];
  for (std::size_t row = 0; row < ny * nz; ++row) {
    const std::uint8_t* in = a + row * nx;
    std::uint8_t* out = b + row * nx;
    for (std::size_t x = 0; x < nx; ++x)
      out[x] = in[x] | (x > 0 ? in[x - 1] : 0) | (x + 1 < nx ? in[x + 1] : 0);
  }
  // Along y: row y takes rows y − 1 and y + 1 of its slab.
  for (std::size_t z = 0; z < nz; ++z)
    for (std::size_t y = 0; y < ny; ++y) {
      const std::uint8_t* in = b + (z * ny + y) * nx;
      const std::uint8_t* below = y > 0 ? in - nx : in;
      const std::uint8_t* above = y + 1 < ny ? in + nx : in;
      std::uint8_t* out = a + (z * ny + y) * nx;
      for (std::size_t x = 0; x < nx; ++x) out[x] = in[x] | below[x] | above[x];
    }
  // Along z: slab z takes slabs z − 1 and z + 1.
  const std::size_t slab = nx * ny;
  for (std::size_t z = 0; z < nz; ++z) {
    const std::uint8_t* in = a + z * slab;
    const std::uint8_t* below = z > 0 ? in - slab : in;
    const std::uint8_t* above = z + 1 < nz ? in + slab : in;
    std::uint8_t* out = b + z * slab;
    for (std::size_t k = 0; k < slab; ++k) out[k] = in[k] | below[k] | above[k];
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
                        NeighborLists& out, const Parallel& par) {
  (void)points;  // the grid holds its own copy, in cell order
  const std::size_t n = queries.size();
  const Real r2 = radius * radius;
  const SelectFn select = selectFunction();
  out.begin.resize(n);
  out.end.resize(n);
  const std::size_t workers = par.workers();
  out.threadScratch.resize(workers);
  // Queries in FluidWorld's particle order (a Z-curve of the grid's cells)
  // come in runs that share a cell of `grid`: the candidates of a cell are gathered once into
  // coordinate arrays, and each query of the run only computes distances
  // (a loop the compiler vectorises) and appends its list branch-free (the
  // slot is written and kept only within the radius: about one candidate in
  // five is a neighbour, and a branch on it is a coin toss).
  //
  // The lists go straight into out.indices, in blocks of kListBlock entries
  // that a thread claims (an atomic counter) when its last block is full.
  // A list never straddles blocks. There is no thread-local copy to gather
  // afterwards: the copy, and the doubling of the vectors that held it, had
  // made the search's peak memory three times the lists. Which block a
  // thread gets depends on timing, but a list's contents and order do not:
  // they are those of a serial search whatever the thread count. A build that finds the storage too small
  // sizes it from what the lists took and runs again (the first build, and
  // whenever the neighbourhoods grow past the slack).
  for (;;) {
    const std::size_t capacity = out.indices.size();
    std::atomic<std::size_t> nextBlock{0};
    std::atomic<bool> overflow{false};
    std::atomic<std::size_t> needed{0};
    const bool keepDistances = out.keepDistances;
    if (keepDistances && out.distances2.size() != capacity)
      resizeWithoutCopy(out.distances2, capacity);
    for (NeighborLists::ThreadScratch& scratch : out.threadScratch) {
      scratch.at = scratch.limit = 0;
      scratch.spilled = false;
    }
    par.forRange(n, [&](std::size_t k0, std::size_t k1, std::uint32_t worker) {
      // A worker keeps filling its block across the chunks it runs, so that
      // however finely a task system splits the range, each worker leaves
      // at most one partial block.
      NeighborLists::ThreadScratch& scratch = out.threadScratch[worker];
      std::size_t& at = scratch.at;
      std::size_t& limit = scratch.limit;
      bool& spilled = scratch.spilled;  // out of storage: lists are only counted from here on
      std::size_t took = 0, candidates = 0;
      std::size_t lastKey = ~std::size_t(0);
      for (std::size_t i = k0; i < k1; ++i) {
        if (excludeSelf && grid.slotOf(std::uint32_t(i)) == kNotInGrid) {
          out.begin[i] = out.end[i] = std::uint32_t(at);  // left out of the grid
          continue;
        }
        const Vec3 xi = queries[i];
        int c[3];
        grid.cellOf(xi, c);
        const std::size_t key = grid.cellKey(c);
        if (key != lastKey) {
          lastKey = key;
          candidates = 0;
          scratch.runs.clear();
          grid.forEachRunAround(c, [&](std::uint32_t begin, std::uint32_t end) {
            const std::size_t need = candidates + (end - begin);
            if (scratch.candidate.size() < need + kSelectPad) {
              for (auto* v : {&scratch.cx, &scratch.cy, &scratch.cz, &scratch.d2})
                v->resize(2 * need + kSelectPad);
              scratch.candidate.resize(2 * need + kSelectPad);
            }
            scratch.runs.push_back({begin, end, std::uint32_t(candidates)});
            for (std::uint32_t s = begin; s < end; ++s, ++candidates) {
              const Vec3& p = grid.sortedPoint(s);
              scratch.candidate[candidates] = grid.sortedIndex(s);
              scratch.cx[candidates] = p[0];
              scratch.cy[candidates] = p[1];
              scratch.cz[candidates] = p[2];
            }
          });
        }
        // The query's own slot among its candidates, left out (excludeSelf).
        std::size_t self = kNoSelf;
        if (excludeSelf) {
          const std::uint32_t slot = grid.slotOf(std::uint32_t(i));
          for (const NeighborLists::Run& run : scratch.runs)
            if (slot >= run.begin && slot < run.end) {
              self = run.at + (slot - run.begin);
              break;
            }
        }
        // Which candidates are within the radius, into the worker's scratch
        // (in L1); then their indices and distances into the lists.
        if (scratch.keptAt.size() < candidates + kSelectPad) {
          scratch.keptAt.resize(2 * candidates + kSelectPad);
          scratch.keptD2.resize(2 * candidates + kSelectPad);
        }
        const Candidates cand{scratch.cx.data(), scratch.cy.data(), scratch.cz.data(), candidates};
        const std::uint32_t* keptAt = scratch.keptAt.data();
        const std::size_t kept = select(cand, xi, r2, self, scratch.d2.data(),
                                        scratch.keptAt.data(), scratch.keptD2.data());
        if (!spilled && at + kept > limit) {
          const std::size_t blocks = (std::max(kept, kListBlock) + kListBlock - 1) / kListBlock;
          at = nextBlock.fetch_add(blocks) * kListBlock;
          limit = at + blocks * kListBlock;
          spilled = limit > capacity;
        }
        if (!spilled) {
          std::uint32_t* dst = out.indices.data() + at;
          const std::uint32_t* candidate = scratch.candidate.data();
          for (std::size_t e = 0; e < kept; ++e) dst[e] = candidate[keptAt[e]];
          // Eigen's squaredNorm(): the densities from these equal those from
          // (x_i − x_j).norm() to the bit.
          if (keepDistances)
            std::copy(scratch.keptD2.data(), scratch.keptD2.data() + kept,
                      out.distances2.data() + at);
        }
        out.begin[i] = std::uint32_t(at);
        out.end[i] = std::uint32_t(at + kept);
        if (!spilled) at += kept;
        took += kept;
      }
      needed += took;
      if (spilled) overflow = true;
    });
    if (!overflow) return;
    // Room for the lists, a sixteenth more, and per thread a partial block
    // and the block ends no list fitted into.
    const std::size_t total = needed.load();
    const std::size_t want = total + total / 16 + (workers + 1) * 2 * kListBlock;
    // Past 2^32 entries (16 GiB of indices alone) the lists cannot be
    // indexed: that is running out of memory, reported as every allocation
    // failure in the library is, by std::bad_alloc (FluidWorld::step).
    if (want > std::size_t(std::numeric_limits<std::uint32_t>::max())) throw std::bad_alloc();
    resizeWithoutCopy(out.indices, (want + kListBlock - 1) / kListBlock * kListBlock);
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

Aabb finiteBounds(std::span<const Vec3> x) {
  Aabb bounds{Vec3::Constant(std::numeric_limits<Real>::max()),
              Vec3::Constant(std::numeric_limits<Real>::lowest())};
  for (const Vec3& p : x)
    if (p.allFinite()) {
      bounds.lo = bounds.lo.cwiseMin(p);
      bounds.hi = bounds.hi.cwiseMax(p);
    }
  if (!(bounds.lo.array() <= bounds.hi.array()).all()) bounds = Aabb{};
  return bounds;
}

std::vector<std::uint32_t> UniformGrid::zOrder() const {
  // The occupied cells in Morton order (ties, possible only on axes longer
  // than 2^21 cells, by cell index); a cell's points are consecutive in
  // m_sorted and in index order already (the counting sort is stable).
  struct Cell {
    std::uint64_t key;
    std::uint32_t index;
  };
  std::vector<Cell> cells;
  for (int z = 0; z < m_dims[2]; ++z)
    for (int y = 0; y < m_dims[1]; ++y)
      for (int x = 0; x < m_dims[0]; ++x) {
        const int c[3] = {x, y, z};
        const std::size_t index = cellKey(c);
        if (m_cellStart[index] == m_cellStart[index + 1]) continue;
        cells.push_back({spreadBits(std::uint64_t(x)) | spreadBits(std::uint64_t(y)) << 1 |
                             spreadBits(std::uint64_t(z)) << 2,
                         std::uint32_t(index)});
      }
  std::sort(cells.begin(), cells.end(), [](const Cell& a, const Cell& b) {
    return a.key != b.key ? a.key < b.key : a.index < b.index;
  });
  std::vector<std::uint32_t> perm;
  perm.reserve(m_sorted.size());
  for (const Cell& cell : cells)
    perm.insert(perm.end(), m_sorted.begin() + m_cellStart[cell.index],
                m_sorted.begin() + m_cellStart[cell.index + 1]);
  for (std::size_t i = 0; i < m_slotOfPoint.size(); ++i)
    if (m_slotOfPoint[i] == kNotInGrid) perm.push_back(std::uint32_t(i));
  return perm;
}

}  // namespace flotsam
