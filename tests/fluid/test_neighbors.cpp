// The grid search against the definition of a neighbour list: every point
// closer than the radius, found by brute force over all pairs.
#include "cpu_features.h"
#include "neighbors/neighbor_search.h"  // the core's own, from src/

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>
#include <span>
#include <utility>
#include <vector>

namespace flotsam {
namespace {

using List = std::vector<std::uint32_t>;

// Pairs closer than the radius, by the same test the grid uses
// (|x_j − x_i|² < R², in Real), so the comparison is exact.
std::vector<List> bruteForce(std::span<const Vec3> points, std::span<const Vec3> queries,
                             Real radius, bool excludeSelf) {
  std::vector<List> out(queries.size());
  const Real r2 = radius * radius;
  for (std::size_t i = 0; i < queries.size(); ++i)
    for (std::size_t j = 0; j < points.size(); ++j) {
      if (excludeSelf && i == j) continue;
      if ((points[j] - queries[i]).squaredNorm() < r2) out[i].push_back(std::uint32_t(j));
    }
  return out;
}

std::vector<List> sortedLists(const NeighborLists& lists) {
  std::vector<List> out(lists.queryCount());
  for (std::size_t i = 0; i < out.size(); ++i) {
    const auto of = lists.of(i);
    out[i].assign(of.begin(), of.end());
    std::sort(out[i].begin(), out[i].end());
  }
  return out;
}

Aabb boundsOf(std::span<const Vec3> points) {
  Aabb box{points[0], points[0]};
  for (const Vec3& p : points) {
    box.lo = box.lo.cwiseMin(p);
    box.hi = box.hi.cwiseMax(p);
  }
  return box;
}

std::vector<Vec3> uniformPoints(std::size_t n, const Aabb& box, unsigned seed) {
  std::mt19937 rng(seed);
  std::vector<Vec3> points(n);
  for (Vec3& p : points)
    for (int a = 0; a < 3; ++a)
      p[a] = std::uniform_real_distribution<Real>(box.lo[a], box.hi[a])(rng);
  return points;
}

// Gaussian blobs: cells with dozens of points next to empty ones.
std::vector<Vec3> clusteredPoints(std::size_t n, unsigned seed) {
  std::mt19937 rng(seed);
  const Vec3 centres[] = {Vec3(0, 0, 0), Vec3(0.3f, 0.1f, 0), Vec3(0.1f, 0.5f, -0.2f)};
  std::normal_distribution<Real> gauss(0, Real(0.03));
  std::vector<Vec3> points(n);
  for (std::size_t i = 0; i < n; ++i)
    points[i] = centres[i % 3] + Vec3(gauss(rng), gauss(rng), gauss(rng));
  return points;
}

struct SearchCase {
  const char* name;
  std::vector<Vec3> points;
  Aabb region;
  Real radius;
  std::size_t maxCells = std::size_t(1) << 24;
};

std::vector<SearchCase> searchCases() {
  std::vector<SearchCase> cases;
  const Aabb unit{Vec3::Zero(), Vec3::Ones()};
  auto uniform = uniformPoints(3000, unit, 1);
  cases.push_back({"uniform", uniform, boundsOf(uniform), Real(0.08)});
  auto blobs = clusteredPoints(3000, 2);
  cases.push_back({"clustered", blobs, boundsOf(blobs), Real(0.04)});
  // Points far outside the grid's region: the grid covers only the middle of
  // the cloud, and strays 100 radii away are clamped into border cells.
  auto strays = uniformPoints(2000, unit, 3);
  const auto far = uniformPoints(300, Aabb{Vec3::Constant(-8), Vec3::Constant(9)}, 4);
  strays.insert(strays.end(), far.begin(), far.end());
  // A few pairs of strays within the radius of each other, outside the region.
  for (int k = 0; k < 20; ++k) {
    const Vec3 p = Vec3(-5 + Real(0.5) * k, 7, -3);
    strays.push_back(p);
    strays.push_back(p + Vec3(Real(0.03), Real(-0.02), Real(0.01)));
  }
  cases.push_back({"outside region", strays,
                   Aabb{Vec3::Constant(Real(0.3)), Vec3::Constant(Real(0.7))}, Real(0.08)});
  // A cell budget so small that the grid must widen its cells beyond the
  // radius (12³ cells of 0.08 wanted, at most 512 allowed).
  auto wide = uniformPoints(2000, unit, 5);
  cases.push_back({"widened cells", wide, boundsOf(wide), Real(0.08), 512});
  return cases;
}

TEST(NeighborSearch, EqualsBruteForceWhenPointsAreUniformClusteredOrOutsideTheRegion) {
  for (const SearchCase& c : searchCases())
    for (bool excludeSelf : {true, false}) {
      UniformGrid grid;
      grid.build(c.points, c.radius, c.region, false, c.maxCells);
      ASSERT_EQ(grid.size(), c.points.size()) << c.name;
      EXPECT_LE(std::size_t(grid.dims()[0]) * grid.dims()[1] * grid.dims()[2], c.maxCells);
      NeighborLists lists;
      buildNeighborLists(grid, c.points, c.points, c.radius, excludeSelf, lists, Parallel());
      ASSERT_EQ(lists.queryCount(), c.points.size());
      const auto expected = bruteForce(c.points, c.points, c.radius, excludeSelf);
      const auto found = sortedLists(lists);
      std::size_t pairs = 0, wrong = 0;
      for (std::size_t i = 0; i < expected.size(); ++i) {
        pairs += expected[i].size();
        if (found[i] != expected[i]) ++wrong;
      }
      EXPECT_EQ(wrong, 0u) << c.name << " excludeSelf=" << excludeSelf << ": " << wrong << " of "
                           << expected.size() << " lists differ";
      EXPECT_GT(pairs, c.points.size()) << c.name << ": the case must have neighbours to find";
    }
}

TEST(NeighborSearch, FindsPairsJustInsideTheRadiusWhenTheyStraddleCellBorders) {
  // The adversarial case for the claim "two points within the radius fall in
  // adjacent cells": pairs along x whose separation is the largest float
  // below the radius, the first point just below a cell border, the second
  // just below the next-but-one border. In exact arithmetic they are in
  // cells k−1 and k; (x − origin)·(1/cell) rounds, so with cells exactly one
  // radius wide the second can land in cell k+1 and the pair is missed.
  std::mt19937 rng(12);
  std::uniform_real_distribution<Real> u(0, 1);
  std::size_t pairs = 0, missed = 0;
  for (int trial = 0; trial < 20; ++trial) {
    const Real radius = Real(0.04) * (1 + u(rng));
    const Vec3 origin(3 * u(rng) - Real(1.5), u(rng), u(rng));
    std::vector<Vec3> points;
    for (int k = 0; k < 500; ++k) {
      const Real border = origin.x() + Real(1 + int(20 * u(rng))) * radius;
      Real x1 = std::nextafter(border, Real(-1e9));
      for (int t = int(8 * u(rng)); t > 0; --t) x1 = std::nextafter(x1, Real(-1e9));
      Vec3 p1(x1, origin.y() + Real(0.5), origin.z() + Real(0.5)), p2 = p1;
      p2.x() = x1 + radius;
      while (!((p2 - p1).squaredNorm() < radius * radius))
        p2.x() = std::nextafter(p2.x(), Real(-1e9));
      points.push_back(p1);
      points.push_back(p2);
    }
    UniformGrid grid;
    grid.build(points, radius, Aabb{origin, origin + Vec3::Constant(22 * radius)}, false);
    NeighborLists lists;
    buildNeighborLists(grid, points, points, radius, true, lists, Parallel());
    for (std::size_t i = 0; i < points.size(); i += 2) {
      ++pairs;
      const auto of = lists.of(i);
      if (std::find(of.begin(), of.end(), std::uint32_t(i + 1)) == of.end()) ++missed;
    }
  }
  EXPECT_EQ(missed, 0u) << "missed " << missed << " of " << pairs << " pairs";
}

TEST(NeighborSearch, EqualsBruteForceWhenQueriesAreAnotherSet) {
  // Fluid queries against boundary points, as the world does it.
  const Aabb unit{Vec3::Zero(), Vec3::Ones()};
  const auto points = uniformPoints(2000, unit, 6);
  const auto queries = uniformPoints(500, Aabb{Vec3::Constant(-1), Vec3::Constant(2)}, 7);
  UniformGrid grid;
  grid.build(points, Real(0.1), boundsOf(points), false);
  NeighborLists lists;
  ThreadPool pool(2);
  buildNeighborLists(grid, points, queries, Real(0.1), false, lists, Parallel(&pool.taskSystem()));
  EXPECT_EQ(sortedLists(lists), bruteForce(points, queries, Real(0.1), false));
}

TEST(NeighborSearch, GivesIdenticalListsWhenRunOnOneOrTwoThreads) {
  for (const SearchCase& c : searchCases()) {
    UniformGrid grid;
    grid.build(c.points, c.radius, c.region, false, c.maxCells);
    NeighborLists one, two;
    buildNeighborLists(grid, c.points, c.points, c.radius, true, one, Parallel());
    ThreadPool pool(2);
    buildNeighborLists(grid, c.points, c.points, c.radius, true, two, Parallel(&pool.taskSystem()));
    // Not just the same sets: the same order, which the solvers' sums
    // follow. (Where in `indices` a list lies depends on the threads.)
    ASSERT_EQ(one.queryCount(), two.queryCount()) << c.name;
    for (std::size_t i = 0; i < one.queryCount(); ++i) {
      const auto a = one.of(i), b = two.of(i);
      ASSERT_TRUE(std::equal(a.begin(), a.end(), b.begin(), b.end())) << c.name << ", query " << i;
    }
  }
}

// The points inside `region` and their indices in `points`.
std::pair<std::vector<Vec3>, std::vector<std::uint32_t>> pointsInside(std::span<const Vec3> points,
                                                                      const Aabb& region) {
  std::pair<std::vector<Vec3>, std::vector<std::uint32_t>> out;
  for (std::size_t i = 0; i < points.size(); ++i)
    if (region.contains(points[i])) {
      out.first.push_back(points[i]);
      out.second.push_back(std::uint32_t(i));
    }
  return out;
}

TEST(NeighborSearch, DropsExactlyThePointsOutsideTheRegionWhenSkipOutside) {
  const auto points = uniformPoints(4000, Aabb{Vec3::Zero(), Vec3::Ones()}, 8);
  const Aabb region{Vec3(Real(0.2), Real(0.1), Real(0.3)), Vec3(Real(0.7), Real(0.9), Real(0.6))};
  const Real radius = Real(0.07);
  UniformGrid grid;
  grid.build(points, radius, region, true);
  const auto [inside, insideIndex] = pointsInside(points, region);
  ASSERT_GT(inside.size(), 100u);
  ASSERT_LT(inside.size(), points.size());
  EXPECT_EQ(grid.size(), inside.size());
  // Queries anywhere find exactly the inside points within the radius.
  const auto queries = uniformPoints(800, Aabb{Vec3::Zero(), Vec3::Ones()}, 9);
  NeighborLists lists;
  buildNeighborLists(grid, points, queries, radius, false, lists, Parallel());
  auto expected = bruteForce(inside, queries, radius, false);
  for (List& l : expected)
    for (std::uint32_t& k : l) k = insideIndex[k];
  EXPECT_EQ(sortedLists(lists), expected);
}

TEST(NeighborSearch, KeepsListsMutualWhenTheGridSkipsSomeOfItsOwnPoints) {
  // The fluid's grid leaves out water that fell past everything: its own
  // points, queried with excludeSelf. Truth: brute force over the points
  // inside the region for the inside ones, an empty list for each point
  // left out, so that j lists i exactly when i lists j.
  const auto points = uniformPoints(3000, Aabb{Vec3::Zero(), Vec3::Ones()}, 11);
  const Aabb region{Vec3(Real(0.1), Real(0.2), Real(0.1)), Vec3(Real(0.9), Real(0.7), Real(0.8))};
  const Real radius = Real(0.08);
  UniformGrid grid;
  grid.build(points, radius, region, true);
  NeighborLists lists;
  buildNeighborLists(grid, points, points, radius, true, lists, Parallel());
  const auto [inside, insideIndex] = pointsInside(points, region);
  ASSERT_GT(inside.size(), 100u);
  ASSERT_LT(inside.size(), points.size());
  const auto expectedInside = bruteForce(inside, inside, radius, true);
  std::vector<List> expected(points.size());
  for (std::size_t k = 0; k < inside.size(); ++k)
    for (std::uint32_t j : expectedInside[k]) expected[insideIndex[k]].push_back(insideIndex[j]);
  EXPECT_EQ(sortedLists(lists), expected);
  // The reordering keeps every point: those left out follow, in index order.
  const auto perm = grid.zOrder();
  ASSERT_EQ(perm.size(), points.size());
  std::vector<std::uint32_t> outside;
  for (std::size_t i = 0; i < points.size(); ++i)
    if (!region.contains(points[i])) outside.push_back(std::uint32_t(i));
  EXPECT_EQ(std::vector<std::uint32_t>(perm.end() - std::ptrdiff_t(outside.size()), perm.end()),
            outside);
}

TEST(NeighborSearch, ReturnsEmptyListsWhenThereAreNoPoints) {
  UniformGrid grid;
  const std::vector<Vec3> none;
  grid.build(none, Real(0.1), Aabb{Vec3::Zero(), Vec3::Ones()}, false);
  EXPECT_EQ(grid.size(), 0u);
  const std::vector<Vec3> queries = {Vec3::Zero(), Vec3::Constant(Real(0.5))};
  NeighborLists lists;
  buildNeighborLists(grid, none, queries, Real(0.1), false, lists, Parallel());
  ASSERT_EQ(lists.queryCount(), 2u);
  EXPECT_TRUE(lists.of(0).empty());
  EXPECT_TRUE(lists.of(1).empty());
}

TEST(ZOrder, IsAPermutationWhenPointsAreClustered) {
  auto points = clusteredPoints(5000, 10);
  // Duplicates exercise the tie rule.
  points.insert(points.end(), points.begin(), points.begin() + 100);
  UniformGrid grid;
  grid.build(points, Real(0.04), boundsOf(points), false);
  const auto perm = grid.zOrder();
  ASSERT_EQ(perm.size(), points.size());
  std::vector<std::uint32_t> sorted = perm;
  std::sort(sorted.begin(), sorted.end());
  std::vector<std::uint32_t> identity(points.size());
  std::iota(identity.begin(), identity.end(), 0u);
  EXPECT_EQ(sorted, identity);
}

TEST(ZOrder, KeepsIndexOrderWhenPointsShareACell) {
  const std::vector<Vec3> points(10, Vec3(Real(0.01), Real(0.02), Real(0.03)));
  UniformGrid grid;
  grid.build(points, Real(1), boundsOf(points), false);
  const auto perm = grid.zOrder();
  std::vector<std::uint32_t> identity(points.size());
  std::iota(identity.begin(), identity.end(), 0u);
  EXPECT_EQ(perm, identity);
}

TEST(GridZOrder, PutsEachCellsPointsTogetherInIndexOrderWhenPointsAreClustered) {
  // The order FluidWorld keeps its particles in: a permutation in which the
  // points of one grid cell are consecutive and keep their index order.
  const auto points = clusteredPoints(5000, 12);
  UniformGrid grid;
  grid.build(points, Real(0.04), boundsOf(points), false);
  const auto perm = grid.zOrder();
  std::vector<std::uint32_t> sorted = perm;
  std::sort(sorted.begin(), sorted.end());
  std::vector<std::uint32_t> identity(points.size());
  std::iota(identity.begin(), identity.end(), 0u);
  ASSERT_EQ(sorted, identity);
  std::size_t lastKey = ~std::size_t(0);
  std::vector<std::size_t> seen;
  for (std::size_t k = 0; k < perm.size(); ++k) {
    int c[3];
    grid.cellOf(points[perm[k]], c);
    const std::size_t key = grid.cellKey(c);
    if (key != lastKey) {
      EXPECT_EQ(std::find(seen.begin(), seen.end(), key), seen.end())
          << "cell visited twice, at " << k;
      seen.push_back(key);
      lastKey = key;
    } else {
      EXPECT_LT(perm[k - 1], perm[k]) << "index order within a cell, at " << k;
    }
  }
}

TEST(NeighborSearch, PutsCellsAtFixedPlacesWhenTheRegionMoves) {
  // A point keeps its cell's corner when the region around it shifts by
  // less than a cell: the grid's origin is a multiple of the cell size.
  const std::vector<Vec3> points = {Vec3(Real(0.337), Real(0.512), Real(0.901))};
  UniformGrid a, b;
  a.build(points, Real(0.1), Aabb{Vec3::Zero(), Vec3::Ones()}, false);
  b.build(points, Real(0.1), Aabb{Vec3::Constant(Real(0.03)), Vec3::Ones()}, false);
  int ca[3], cb[3];
  a.cellOf(points[0], ca);
  b.cellOf(points[0], cb);
  for (int k = 0; k < 3; ++k) EXPECT_EQ(ca[k], cb[k]) << "axis " << k;
}

TEST(ZOrder, VisitsTheFourQuadrantsOfASquareInMortonOrder) {
  // One point per cell of a 2×2×1 block, given in reverse order: the Morton
  // order of cells (x bit lowest) is (0,0), (1,0), (0,1), (1,1).
  const std::vector<Vec3> points = {Vec3(1.5f, 1.5f, 0.5f), Vec3(0.5f, 1.5f, 0.5f),
                                    Vec3(1.5f, 0.5f, 0.5f), Vec3(0.5f, 0.5f, 0.5f)};
  UniformGrid grid;
  grid.build(points, Real(1), boundsOf(points), false);
  EXPECT_EQ(grid.zOrder(), (std::vector<std::uint32_t>{3, 2, 1, 0}));
}

TEST(NeighborSearch, KeepsEachEntrysSquaredDistanceAsSquaredNormComputesIt) {
  // The densities take r from these: they must be (x_i − x_j).squaredNorm()
  // to the bit, or a step's numbers change with the search.
  for (const SearchCase& c : searchCases()) {
    UniformGrid grid;
    grid.build(c.points, c.radius, c.region, false, c.maxCells);
    NeighborLists lists;
    lists.keepDistances = true;
    ThreadPool pool(2);
    buildNeighborLists(grid, c.points, c.points, c.radius, true, lists,
                       Parallel(&pool.taskSystem()));
    EXPECT_EQ(sortedLists(lists), bruteForce(c.points, c.points, c.radius, true)) << c.name;
    std::size_t entries = 0;
    for (std::size_t i = 0; i < lists.queryCount(); ++i)
      for (std::uint32_t k = lists.begin[i]; k < lists.end[i]; ++k, ++entries) {
        const Real expected = (c.points[i] - c.points[lists.indices[k]]).squaredNorm();
        ASSERT_EQ(lists.distances2[k], expected) << c.name << ", query " << i;
      }
    EXPECT_GT(entries, 0u) << c.name;
  }
}

TEST(NeighborSearch, GivesTheSameListsAndDistancesOnItsVectorAndPortablePaths) {
  // The vector path picks candidates eight at a time: the same lists in the
  // same order, and the same distances to the bit, whatever the candidates
  // count, including pairs at exactly the radius (not neighbours), queries
  // that are their own candidates, duplicates, and points at infinity or NaN.
  if (!searchHasVectorPath()) GTEST_SKIP() << "no vector path on this processor or build";
  std::vector<SearchCase> cases = searchCases();
  std::vector<Vec3> lattice;  // spacing = radius: neighbours at exactly the radius
  for (int x = 0; x < 9; ++x)
    for (int y = 0; y < 9; ++y)
      for (int z = 0; z < 9; ++z) lattice.push_back(Real(0.05) * Vec3(Real(x), Real(y), Real(z)));
  lattice.insert(lattice.end(), lattice.begin(), lattice.begin() + 40);  // duplicates
  const Real inf = std::numeric_limits<Real>::infinity();
  lattice.push_back(Vec3(inf, 0, 0));
  lattice.push_back(Vec3(std::numeric_limits<Real>::quiet_NaN(), Real(0.1), Real(0.1)));
  lattice.push_back(Vec3(Real(0.1), -inf, Real(0.1)));
  cases.push_back({"lattice", lattice, Aabb{Vec3::Zero(), Vec3::Constant(Real(0.4))}, Real(0.05)});
  for (const SearchCase& c : cases)
    for (bool excludeSelf : {true, false}) {
      UniformGrid grid;
      grid.build(c.points, c.radius, c.region, false, c.maxCells);
      NeighborLists lists[2];
      for (int portable = 0; portable < 2; ++portable) {
        forcePortablePaths(portable == 1);
        lists[portable].keepDistances = true;
        ThreadPool pool(2);
        buildNeighborLists(grid, c.points, c.points, c.radius, excludeSelf, lists[portable],
                           Parallel(&pool.taskSystem()));
      }
      forcePortablePaths(false);
      const NeighborLists &vec = lists[0], &port = lists[1];
      std::size_t entries = 0;
      for (std::size_t i = 0; i < c.points.size(); ++i) {
        const auto a = vec.of(i), b = port.of(i);
        ASSERT_TRUE(std::equal(a.begin(), a.end(), b.begin(), b.end()))
            << c.name << ", query " << i;
        for (std::size_t e = 0; e < a.size(); ++e, ++entries)
          ASSERT_EQ(vec.distances2[vec.begin[i] + e], port.distances2[port.begin[i] + e])
              << c.name << ", query " << i;
      }
      EXPECT_GT(entries, 0u) << c.name;
    }
}

TEST(NeighborhoodMarks, KeepEveryQueryWithANeighbourHoweverFarOutsideTheGrid) {
  // The marks decide which boundary samples a step searches: a query with
  // a point within the radius (brute force) must never be dropped.
  for (const SearchCase& c : searchCases()) {
    UniformGrid grid;
    grid.build(c.points, c.radius, c.region, false, c.maxCells);
    std::vector<std::uint8_t> near;
    grid.markNeighborhoods(near);
    const Aabb wide{c.region.lo - Vec3::Constant(1), c.region.hi + Vec3::Constant(1)};
    const auto queries = uniformPoints(4000, wide, 11);
    const auto truth = bruteForce(c.points, queries, c.radius, false);
    for (std::size_t i = 0; i < queries.size(); ++i) {
      if (truth[i].empty()) continue;
      ASSERT_TRUE(grid.mayHaveNeighbors(near, queries[i]))
          << c.name << ": query " << i << " has " << truth[i].size()
          << " neighbours but was dropped";
    }
  }
}

TEST(NeighborhoodMarks, DropQueriesInTheEmptyCellsBetweenClusters) {
  // Between Gaussian blobs most cells are empty: a query there farther than
  // two cells from every point is dropped (else the marks save nothing).
  const SearchCase c = searchCases()[1];
  ASSERT_STREQ(c.name, "clustered");
  UniformGrid grid;
  grid.build(c.points, c.radius, c.region, false, c.maxCells);
  std::vector<std::uint8_t> near;
  grid.markNeighborhoods(near);
  const auto queries = uniformPoints(4000, c.region, 12);
  std::size_t far = 0, dropped = 0;
  const Real twoCells = 2 * c.radius * Real(std::sqrt(3.0));
  for (const Vec3& q : queries) {
    Real nearest = std::numeric_limits<Real>::infinity();
    for (const Vec3& p : c.points) nearest = std::min(nearest, (p - q).norm());
    if (nearest <= twoCells) continue;
    ++far;
    dropped += !grid.mayHaveNeighbors(near, q);
  }
  ASSERT_GT(far, 100u) << "the clusters leave too little empty space to test";
  EXPECT_EQ(dropped, far);
}

}  // namespace
}  // namespace flotsam
