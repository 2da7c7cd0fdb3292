// The Amanatides–Woo cell walk (full traversal, paper 4.2) against a brute-force ray/box
// test of every cell of the grid, in double precision.
#include "pbvr/Ray.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <cstdio>
#include <random>
#include <set>
#include <tuple>
#include <vector>

namespace pbvr
{
namespace
{

const glm::ivec3 kCells(7, 5, 9); // a volume of dims 8 x 6 x 10

// The ray's parameter interval inside the closed box [lo, hi] intersected with [t0, t1],
// in double; an independent slab test (not intersectBox). Returns false if empty.
bool slab(const Ray& r, glm::dvec3 lo, glm::dvec3 hi, double t0, double t1, double& a, double& b)
{
  a = t0;
  b = t1;
  for (int k = 0; k < 3; ++k)
  {
    const double o = r.origin[k], d = r.dir[k];
    if (d == 0.0)
    {
      if (o < lo[k] || o > hi[k])
        return false;
      continue;
    }
    double ta = (lo[k] - o) / d, tb = (hi[k] - o) / d;
    if (ta > tb)
      std::swap(ta, tb);
    a = std::max(a, ta);
    b = std::min(b, tb);
  }
  return a <= b;
}

Ray makeRay(glm::vec3 o, glm::vec3 d)
{
  Ray r;
  r.origin = o;
  r.dir = glm::normalize(d);
  return r;
}

struct Visit
{
  glm::ivec3 cell;
  float tIn, tOut;
};

// Checks one ray; returns the number of cells visited. Tolerances: 1e-4 voxels in
// position, which is far above the float rounding of a walk of a few tens of voxels
// (ulp(32) ~ 4e-6) and far below a cell.
int checkWalk(const Ray& r, Interval span, const char* kind, int id)
{
  constexpr double kEps = 1e-4;
  std::vector<Visit> visits;
  CellWalk walk;
  walk.begin(r, span, kCells);
  Visit v;
  while (walk.next(v.cell, v.tIn, v.tOut))
  {
    visits.push_back(v);
    if (visits.size() > 1000)
      break;
  }
  SCOPED_TRACE(::testing::Message() << kind << " ray " << id << " origin (" << r.origin.x << ", " << r.origin.y << ", "
                                    << r.origin.z << ") dir (" << r.dir.x << ", " << r.dir.y << ", " << r.dir.z
                                    << ") span [" << span.t0 << ", " << span.t1 << "]");
  if (span.empty())
  {
    EXPECT_TRUE(visits.empty());
    return 0;
  }
  EXPECT_FALSE(visits.empty());
  if (visits.empty())
    return 0;

  std::set<std::tuple<int, int, int>> seen;
  for (size_t k = 0; k < visits.size(); ++k)
  {
    const Visit& w = visits[k];
    for (int a = 0; a < 3; ++a)
    {
      EXPECT_GE(w.cell[a], 0);
      EXPECT_LT(w.cell[a], kCells[a]);
    }
    EXPECT_TRUE(seen.insert({ w.cell.x, w.cell.y, w.cell.z }).second) << "cell visited twice";
    EXPECT_LE(w.tIn, w.tOut);
    if (k > 0)
    {
      // Contiguous: each stay starts where the last one ended; and Amanatides–Woo steps
      // one axis at a time, so consecutive cells are face neighbours (the tightest case
      // of sharing a face, edge or corner).
      EXPECT_EQ(w.tIn, visits[k - 1].tOut);
      const glm::ivec3 step = glm::abs(w.cell - visits[k - 1].cell);
      EXPECT_EQ(step.x + step.y + step.z, 1);
    }
    // Near the ray: the cell widened by kEps meets the ray, and the reported stay lies
    // inside that widened cell.
    const glm::dvec3 lo = glm::dvec3(w.cell) - kEps, hi = glm::dvec3(w.cell) + 1.0 + kEps;
    double a, b;
    EXPECT_TRUE(slab(r, lo, hi, double(span.t0) - kEps, double(span.t1) + kEps, a, b)) << "visited cell off the ray";
    for (float t : { w.tIn, w.tOut })
      for (int ax = 0; ax < 3; ++ax)
      {
        const double p = double(r.origin[ax]) + double(t) * double(r.dir[ax]);
        EXPECT_GE(p, lo[ax]);
        EXPECT_LE(p, hi[ax]);
      }
  }
  // The union of the stays covers the span.
  EXPECT_NEAR(visits.front().tIn, span.t0, kEps);
  EXPECT_NEAR(visits.back().tOut, span.t1, kEps);

  // Every cell the ray really crosses is visited: crossing the cell shrunk by kEps for
  // longer than kEps. (A ray lying in a face plane crosses neither neighbour's interior;
  // the walk picks one and coverage above checks it is there.)
  for (int k = 0; k < kCells.z; ++k)
    for (int j = 0; j < kCells.y; ++j)
      for (int i = 0; i < kCells.x; ++i)
      {
        double a, b;
        const glm::dvec3 c(i, j, k);
        if (slab(r, c + kEps, c + 1.0 - kEps, span.t0, span.t1, a, b) && b - a > kEps)
          EXPECT_TRUE(seen.count({ i, j, k })) << "cell " << i << " " << j << " " << k << " crossed on [" << a << ", "
                                               << b << "] but not visited";
      }
  return int(visits.size());
}


// Random rays of six kinds (kind = n % 6) and spans over the grid of kCells, the hard
// cases of a cell walk: ties at lattice points, rays in face planes and along edges.
struct RandomRays
{
  static constexpr const char* kinds[6] = { "generic", "axis-parallel", "diagonal", "along-face", "along-edge",
    "grazing-box" };
  std::mt19937 rng;
  std::uniform_real_distribution<float> u{ -1.0f, 1.0f }, unit{ 0.0f, 1.0f };
  std::uniform_int_distribution<int> axis{ 0, 2 }, sign{ 0, 1 };
  const glm::vec3 hiBox{ kCells };

  explicit RandomRays(unsigned seed)
    : rng(seed)
  {
  }
  glm::vec3 randomPoint(float margin)
  {
    return glm::vec3(-margin + unit(rng) * (hiBox.x + 2 * margin), -margin + unit(rng) * (hiBox.y + 2 * margin),
      -margin + unit(rng) * (hiBox.z + 2 * margin));
  }
  glm::vec3 latticePoint()
  {
    return glm::vec3(std::floor(unit(rng) * (hiBox.x + 1)), std::floor(unit(rng) * (hiBox.y + 1)),
      std::floor(unit(rng) * (hiBox.z + 1)));
  }
  // Mostly the whole box; sometimes a span that starts or ends inside it.
  Interval span(const Ray& r)
  {
    float t0 = -kFar, t1 = kFar;
    if (unit(rng) < 0.3f)
      t0 = -5.0f + 15.0f * unit(rng);
    if (unit(rng) < 0.3f)
      t1 = t0 + 12.0f * unit(rng);
    return intersectBox(r, glm::vec3(0.0f), hiBox, t0, t1);
  }
  Ray ray(int kind)
  {
    glm::vec3 o, d;
    switch (kind)
    {
      case 0: // random origin (inside or outside) and direction
        o = randomPoint(4.0f);
        d = glm::vec3(u(rng), u(rng), u(rng));
        break;
      case 1: // one axis only; half from lattice coordinates (along an edge or face)
        o = unit(rng) < 0.5f ? randomPoint(1.0f) : latticePoint();
        d = glm::vec3(0.0f);
        d[axis(rng)] = sign(rng) ? 1.0f : -1.0f;
        break;
      case 2: // (+-1, +-1, +-1) through a lattice point: ties at every corner
        o = unit(rng) < 0.6f ? latticePoint() : randomPoint(2.0f);
        d = glm::vec3(sign(rng) ? 1 : -1, sign(rng) ? 1 : -1, sign(rng) ? 1 : -1);
        break;
      case 3: // in a cell face plane: one coordinate integral, that direction component 0
      {
        o = randomPoint(3.0f);
        const int a = axis(rng);
        o[a] = std::floor(unit(rng) * (hiBox[a] + 1));
        d = glm::vec3(u(rng), u(rng), u(rng));
        d[a] = 0.0f;
        break;
      }
      case 4: // along a cell edge line: two integral coordinates, one axis of motion
      {
        o = latticePoint();
        const int a = axis(rng);
        o[a] = -2.0f + unit(rng) * (hiBox[a] + 4);
        d = glm::vec3(0.0f);
        d[a] = sign(rng) ? 1.0f : -1.0f;
        // Tilted half the time within a face plane: crosses edges between lattice lines.
        if (unit(rng) < 0.5f)
          d[(a + 1) % 3] = u(rng);
        break;
      }
      default: // grazing the box: through a point of an outer edge of the grid
      {
        o = latticePoint();
        const int a = axis(rng), b = (a + 1) % 3, c = (a + 2) % 3;
        o[b] = sign(rng) ? hiBox[b] : 0.0f;
        o[c] = sign(rng) ? hiBox[c] : 0.0f;
        o[a] = unit(rng) * hiBox[a];
        d = glm::vec3(u(rng), u(rng), u(rng));
        break;
      }
    }
    if (glm::length(d) < 1e-3f)
      d = glm::vec3(1.0f, 0.0f, 0.0f);
    return makeRay(o, d);
  }
};

TEST(CellWalk, VisitsExactlyTheCrossedCellsInOrder)
{
  RandomRays rays(21);
  int counts[6] = {}, cellsVisited = 0, emptySpans = 0;
  const int kRays = 3000;
  for (int n = 0; n < kRays; ++n)
  {
    const int kind = n % 6;
    const Ray r = rays.ray(kind);
    const Interval span = rays.span(r);
    emptySpans += span.empty();
    cellsVisited += checkWalk(r, span, RandomRays::kinds[kind], n);
    ++counts[kind];
    if (::testing::Test::HasFailure())
      break;
  }
  int total = 0;
  for (int c : counts)
    total += c;
  EXPECT_GE(total, 2000);
  std::printf("[ cell walk ] %d random rays (", total);
  for (int k = 0; k < 6; ++k)
    std::printf("%s%s %d", k ? ", " : "", RandomRays::kinds[k], counts[k]);
  std::printf("); %d empty spans; %d cells visited\n", emptySpans, cellsVisited);
}

// The state of a walk, compared to the bit (floats as their bit patterns: -0 and NaN too).
::testing::AssertionResult sameWalk(const CellWalk& a, const CellWalk& b)
{
  auto bits = [](float f) {
    uint32_t u;
    std::memcpy(&u, &f, sizeof u);
    return u;
  };
  if (a.done != b.done)
    return ::testing::AssertionFailure() << "done " << a.done << " vs " << b.done;
  if (a.done)
    return ::testing::AssertionSuccess(); // an ended walk yields nothing more: its state is unused
  if (a.cell != b.cell || bits(a.t) != bits(b.t))
    return ::testing::AssertionFailure() << "cell (" << a.cell.x << ", " << a.cell.y << ", " << a.cell.z << ") t "
                                         << a.t << " vs (" << b.cell.x << ", " << b.cell.y << ", " << b.cell.z
                                         << ") t " << b.t;
  for (int k = 0; k < 3; ++k)
    if (bits(a.tNext[k]) != bits(b.tNext[k]))
      return ::testing::AssertionFailure() << "tNext[" << k << "] " << a.tNext[k] << " vs " << b.tNext[k];
  return ::testing::AssertionSuccess();
}

// leaveBox passes a box of cells in one move (full traversal over a brick that cannot
// hold the isovalue, sparse walks over a region of such bricks). Whatever the ray and the
// box, the walk after it must be the walk that stepped cell by cell until it was outside
// the box, to the bit, and the cells it yields next the same. Boxes from one cell to the
// whole grid, some not holding the walk's next cell (no move), and rays with a denormal
// direction component (1/d infinite: the cell-by-cell fallback).
TEST(CellWalk, LeaveBoxIsSteppingToTheBit)
{
  RandomRays rays(57);
  std::uniform_int_distribution<int> coin(0, 3);
  int moves = 0, cellsPassed = 0, ended = 0, noMove = 0;
  for (int n = 0; n < 6000 && !::testing::Test::HasFailure(); ++n)
  {
    Ray r = rays.ray(n % 6);
    if (n % 50 == 7)
      r.dir[rays.axis(rays.rng)] = 1e-39f; // denormal
    const Interval span = rays.span(r);
    CellWalk stepped, jumped;
    stepped.begin(r, span, kCells);
    jumped.begin(r, span, kCells);
    SCOPED_TRACE(::testing::Message() << RandomRays::kinds[n % 6] << " ray " << n);
    glm::ivec3 ca, cb;
    float ia, oa, ib, ob;
    for (int guard = 0; !jumped.done && guard < 200; ++guard)
    {
      if (coin(rays.rng) == 0)
      {
        // A random box [lo, hi) in the grid, usually around the walk's next cell.
        glm::ivec3 lo, hi;
        for (int a = 0; a < 3; ++a)
        {
          std::uniform_int_distribution<int> below(0, jumped.cell[a]), above(jumped.cell[a] + 1, kCells[a]);
          lo[a] = glm::clamp(below(rays.rng), 0, kCells[a] - 1);
          hi[a] = glm::clamp(above(rays.rng), lo[a] + 1, kCells[a]);
        }
        if (coin(rays.rng) == 0)
          lo.x = hi.x = 0; // an empty box: the next cell is never inside
        auto inside = [&](glm::ivec3 c) {
          return glm::all(glm::greaterThanEqual(c, lo)) && glm::all(glm::lessThan(c, hi));
        };
        noMove += !inside(jumped.cell);
        while (!stepped.done && inside(stepped.cell))
        {
          stepped.next(ca, ia, oa);
          ++cellsPassed;
        }
        jumped.leaveBox(lo, hi);
        ++moves;
        ended += jumped.done;
        ASSERT_TRUE(sameWalk(stepped, jumped)) << "after leaving box (" << lo.x << ", " << lo.y << ", " << lo.z
                                               << ") - (" << hi.x << ", " << hi.y << ", " << hi.z << ")";
      }
      const bool a = stepped.next(ca, ia, oa), b = jumped.next(cb, ib, ob);
      ASSERT_EQ(a, b);
      if (!a)
        break;
      ASSERT_EQ(ca, cb);
      ASSERT_EQ(ia, ib);
      ASSERT_EQ(oa, ob);
    }
  }
  std::printf("[ figures  ] leaveBox: %d moves over %d cells (%d ended the walk, %d boxes without the next cell)\n",
    moves, cellsPassed, ended, noMove);
  EXPECT_GT(moves, 3000);
  EXPECT_GT(cellsPassed, moves);
  EXPECT_GT(ended, 100);
  EXPECT_GT(noMove, 100);
}

TEST(CellWalk, EmptySpanVisitsNothing)
{
  CellWalk walk;
  walk.begin(makeRay(glm::vec3(1.5f), { 1, 0, 0 }), Interval{}, kCells);
  glm::ivec3 c;
  float a, b;
  EXPECT_FALSE(walk.next(c, a, b));
}

TEST(CellWalk, AxisParallelRayVisitsTheRowOfCells)
{
  // Closed form: along +x through the middle of row (j, k) = (2, 3), every cell 0..6 with
  // stays [i, i+1] (the origin is at x = 0).
  const Ray r = makeRay({ 0.0f, 2.5f, 3.5f }, { 1, 0, 0 });
  CellWalk walk;
  walk.begin(r, intersectBox(r, glm::vec3(0.0f), glm::vec3(kCells), 0.0f, kFar), kCells);
  glm::ivec3 c;
  float a, b;
  for (int i = 0; i < kCells.x; ++i)
  {
    ASSERT_TRUE(walk.next(c, a, b));
    EXPECT_EQ(c, glm::ivec3(i, 2, 3));
    EXPECT_FLOAT_EQ(a, float(i));
    EXPECT_FLOAT_EQ(b, float(i + 1));
  }
  EXPECT_FALSE(walk.next(c, a, b));
}

} // namespace
} // namespace pbvr
