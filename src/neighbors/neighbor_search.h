#pragma once
// Private to the fluid core (tests and benchmarks include it from src/):
// uniform-grid neighbour search with contiguous neighbour lists.
///
/// The grid's cells are at least the search radius wide, so every neighbour of
/// a point lies in the 3×3×3 block of cells around it. Points are sorted by cell
/// with a stable counting sort (O(n), deterministic). Cells are clamped to the
/// grid: a point outside the grid's box lands in a border cell. Clamping is
/// monotone and moves no coordinate across more than it already differed, so
/// two points within the radius still fall in adjacent cells and the search
/// stays exact for points anywhere; a far-away stray only costs time.
#include "parallel.h"

#include <flotsam/real.h>

#include <algorithm>
#include <cstdint>
#include <span>
#include <vector>

namespace flotsam {

/// Bytes a vector holds on the heap.
template <class T>
[[nodiscard]] std::size_t capacityBytes(const std::vector<T>& v) {
  return v.capacity() * sizeof(T);
}

/// UniformGrid::slotOf of a point build() skipped.
constexpr std::uint32_t kNotInGrid = ~0u;

/// Points sorted into a uniform grid.
class UniformGrid {
 public:
  /// Sorts `points` into cells of at least `radius` (m) covering `region`.
  /// Points outside `region` are skipped when `skipOutside` is true (a boundary
  /// sample farther than the radius from every fluid particle is never a
  /// neighbour) and clamped into border cells otherwise. At most `maxCells`
  /// cells are used: cells widen beyond `radius` when the region is large.
  /// The cells' origin is a multiple of the cell size, so cells stay in place
  /// as the region moves. Runs on `par`; the result is the same for any
  /// task system.
  void build(std::span<const Vec3> points, Real radius, const Aabb& region, bool skipOutside,
             std::size_t maxCells = std::size_t(1) << 24, const Parallel& par = Parallel());

  /// Calls f(j) for every point j in the 27 cells around x (a superset of the
  /// points within the radius, in a fixed order); the caller tests the distance.
  template <class F>
  void forEachCandidate(const Vec3& x, F&& f) const {
    forEachCandidateRun(x, [&](std::uint32_t begin, std::uint32_t end) {
      for (std::uint32_t s = begin; s < end; ++s) f(m_sorted[s]);
    });
  }

  /// Calls f(begin, end) for each run [begin, end) of sorted slots in the 27
  /// cells around x, in the order forEachCandidate visits them; slot s holds
  /// point sortedIndex(s) at sortedPoint(s).
  template <class F>
  void forEachCandidateRun(const Vec3& x, F&& f) const {
    int c[3];
    cellOf(x, c);
    forEachRunAround(c, f);
  }

  /// forEachCandidateRun for a point in cell c (from cellOf).
  template <class F>
  void forEachRunAround(const int c[3], F&& f) const {
    const int x0 = std::max(c[0] - 1, 0), x1 = std::min(c[0] + 1, m_dims[0] - 1);
    const int y0 = std::max(c[1] - 1, 0), y1 = std::min(c[1] + 1, m_dims[1] - 1);
    const int z0 = std::max(c[2] - 1, 0), z1 = std::min(c[2] + 1, m_dims[2] - 1);
    for (int z = z0; z <= z1; ++z)
      for (int y = y0; y <= y1; ++y) {
        // Cells adjacent in x are adjacent in memory: one contiguous run.
        const std::size_t row = (std::size_t(z) * m_dims[1] + y) * m_dims[0];
        const std::uint32_t begin = m_cellStart[row + x0];
        const std::uint32_t end = m_cellStart[row + x1 + 1];
        if (begin < end) f(begin, end);
      }
  }

  /// Marks, per cell, whether any point lies in the 3×3×3 block of cells
  /// around it (one byte per cell, in cellKey order): a query whose cell
  /// (cellOf) is unmarked has no point within the radius. Clamping keeps this
  /// exact for queries outside the grid: it moves a cell index no farther
  /// than the unclamped indices differ.
  void markNeighborhoods(std::vector<std::uint8_t>& near) const;
  /// Whether a query at x may have points within the radius, given `near`
  /// from markNeighborhoods.
  [[nodiscard]] bool mayHaveNeighbors(const std::vector<std::uint8_t>& near, const Vec3& x) const {
    int c[3];
    cellOf(x, c);
    return near[cellKey(c)] != 0;
  }

  /// The point in sorted slot s, and its index in the points given to build().
  [[nodiscard]] const Vec3& sortedPoint(std::uint32_t s) const { return m_sortedPoints[s]; }
  [[nodiscard]] std::uint32_t sortedIndex(std::uint32_t s) const { return m_sorted[s]; }
  /// The sorted slot of point i (kNotInGrid for a point build() skipped).
  [[nodiscard]] std::uint32_t slotOf(std::uint32_t i) const { return m_slotOfPoint[i]; }

  /// Number of points that were sorted in (skipped ones excluded).
  [[nodiscard]] std::size_t size() const { return m_sorted.size(); }
  /// Cell coordinates of x, clamped to the grid.
  void cellOf(const Vec3& x, int c[3]) const;
  /// A permutation that orders the points given to build() along a
  /// Z-order (Morton) curve of this grid's cells: perm[k] is the old index
  /// of the point that goes to k. Points of one cell keep their index order
  /// (deterministic). Points that build() skipped follow, in index order.
  /// O(cells +
  /// points + occupied cells · log): the cells are sorted, not the points.
  [[nodiscard]] std::vector<std::uint32_t> zOrder() const;
  /// One number per cell: points in cells of equal keys have the same candidates.
  [[nodiscard]] std::size_t cellKey(const int c[3]) const {
    return (std::size_t(c[2]) * m_dims[1] + c[1]) * m_dims[0] + c[0];
  }
  [[nodiscard]] const int* dims() const { return m_dims; }
  /// Heap bytes held per point (the sorted points and their slots) and per
  /// cell (the cells' starts and the scatter's cursors).
  [[nodiscard]] std::size_t pointBytes() const {
    return capacityBytes(m_sorted) + capacityBytes(m_sortedPoints) + capacityBytes(m_slotOfPoint) +
           capacityBytes(m_cellOfPoint);
  }
  [[nodiscard]] std::size_t cellBytes() const {
    return capacityBytes(m_cellStart) + capacityBytes(m_cursor);
  }

 private:
  // Cell coordinates are computed in double from cells a millionth wider
  // than the radius: in float, (x − origin)/cell rounds by up to ε·(cells
  // from the origin), and a pair just inside the radius could land two cells
  // apart. In double that error is ~1e-16 per cell, far inside the margin.
  Eigen::Vector3d m_origin = Eigen::Vector3d::Zero();
  Eigen::Vector3d m_invCell = Eigen::Vector3d::Ones();
  int m_dims[3] = {1, 1, 1};
  std::vector<std::uint32_t> m_cellStart;  ///< prefix sums, one more than cells
  std::vector<std::uint32_t> m_sorted;     ///< point indices, by cell
  /// The points in m_sorted's order: a query's candidates are read from
  /// contiguous memory instead of gathered from all over the point array.
  std::vector<Vec3> m_sortedPoints;
  std::vector<std::uint32_t> m_slotOfPoint;  ///< inverse of m_sorted
  std::vector<std::uint32_t> m_cellOfPoint;
  std::vector<std::uint32_t> m_cursor;  ///< scatter positions of build()
};

/// Neighbour lists: the neighbours of query i are
/// indices[begin[i] .. end[i]), in the grid's fixed cell order. The lists of
/// a build lie in blocks of `indices` claimed by its threads, so the lists of
/// consecutive queries need not be adjacent, and entries between lists are
/// unused; arrays kept per entry (a pair's kernel gradient, say) are sized
/// as `indices` and indexed alike.
struct NeighborLists {
  std::vector<std::uint32_t> begin, end;
  std::vector<std::uint32_t> indices;
  /// Set before a build to have it keep each entry's squared distance
  /// |x_j − x_i|² (m², to the bit what Eigen's squaredNorm() gives) in
  /// distances2, sized and indexed as `indices`: the density pass then reads
  /// a contiguous array instead of gathering the neighbours' positions
  /// (computeDensitiesAndGradients takes the array over for the kernel
  /// gradients; the next build writes distances again).
  bool keepDistances = false;
  std::vector<Real> distances2;

  [[nodiscard]] std::span<const std::uint32_t> of(std::size_t i) const {
    return {indices.data() + begin[i], indices.data() + end[i]};
  }
  [[nodiscard]] std::size_t queryCount() const { return begin.size(); }

  /// A run of sorted slots [begin, end) gathered to candidate `at` onwards.
  struct Run {
    std::uint32_t begin, end, at;
  };
  /// Per-thread buffers of the last build, kept so that a build allocates
  /// nothing once they have reached their size. Each on cache lines of its
  /// own: a worker writes its block position as it goes, and another
  /// worker's buffers on the same line would be fetched back and forth
  /// between the cores at every query.
  struct alignas(64) ThreadScratch {
    std::vector<std::uint32_t> candidate;  ///< the current cell's candidates
    std::vector<Real> cx, cy, cz, d2;      ///< their coordinates and distances²
    std::vector<Run> runs;                 ///< where the candidates came from
    std::vector<std::uint32_t> keptAt;     ///< positions of the candidates within the radius
    std::vector<Real> keptD2;              ///< and their squared distances
    std::size_t at = 0, limit = 0;         ///< the worker's block of `indices` in a build
    bool spilled = false;                  ///< the worker found `indices` full in a build
  };
  std::vector<ThreadScratch> threadScratch;
};

/// Resizes v to `size` elements. Where that needs more storage, the old
/// storage is released first and 1/16 more is taken: the contents are not
/// kept, no copy is made, and the old and new storage are never held at once
/// (a vector's own growth holds both and doubles).
template <class T>
void resizeWithoutCopy(std::vector<T>& v, std::size_t size) {
  if (v.capacity() < size) {
    std::vector<T>().swap(v);
    v.reserve(size + size / 16);
  }
  v.resize(size);
}

/// Whether buildNeighborLists picks its candidates eight at a time (AVX2,
/// chosen at run time on x86-64 in float builds; forcePortablePaths in
/// cpu_features.h turns it off). The lists are the same
/// either way, entry for entry.
[[nodiscard]] bool searchHasVectorPath();

/// Bounds of the finite points; an empty box at the origin when there are none.
[[nodiscard]] Aabb finiteBounds(std::span<const Vec3> points);

/// For each query point, the points of `grid` (indexing `points`, which the
/// grid was built from) closer than `radius`. With `excludeSelf`, queries and
/// points are the same set and i is left out of its own list, and a point
/// the grid skipped (outside its region) gets an empty list, so that
/// neighbourhoods stay mutual: none of the grid's points lists it. Runs on
/// `par`. Queries that share a cell and come one after the
/// other (points in UniformGrid::zOrder) share the work of gathering their
/// candidates. The lists are the same for any task system. Throws
/// std::bad_alloc when the lists would pass 2^32 entries.
void buildNeighborLists(const UniformGrid& grid, std::span<const Vec3> points,
                        std::span<const Vec3> queries, Real radius, bool excludeSelf,
                        NeighborLists& out, const Parallel& par);

}  // namespace flotsam
