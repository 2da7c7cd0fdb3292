// Rays in index space, ray/box intersection and the Amanatides–Woo cell walk.
#pragma once

#include "pbvr/Config.h"

namespace pbvr
{

/// A ray in index space; `dir` has unit length, so t is measured in voxels.
struct Ray
{
  glm::vec3 origin{ 0.0f };
  glm::vec3 dir{ 0.0f, 0.0f, 1.0f };

  PBVR_HOSTDEV glm::vec3 at(float t) const { return origin + t * dir; }
};

/// A parameter interval [t0, t1]; empty when t0 > t1 or either end is NaN.
struct Interval
{
  float t0 = 0.0f;
  float t1 = -1.0f;

  PBVR_HOSTDEV bool empty() const { return !(t0 <= t1); }
};

/// Slab test of the ray against the box [lo, hi], restricted to [tMin, tMax].
/// An axis with a zero direction component is handled explicitly (no 0 * inf = NaN): the
/// ray is then inside that slab for all t or for none. A ray that only grazes an edge or
/// a face returns a zero-length interval, not a miss.
PBVR_HOSTDEV inline Interval intersectBox(const Ray& ray, glm::vec3 lo, glm::vec3 hi, float tMin, float tMax)
{
  Interval r{ tMin, tMax };
  for (int a = 0; a < 3; ++a)
  {
    const float o = ray.origin[a], d = ray.dir[a];
    if (d == 0.0f)
    {
      if (!(o >= lo[a] && o <= hi[a]))
        return Interval{};
      continue;
    }
    const float inv = 1.0f / d;
    float ta = (lo[a] - o) * inv, tb = (hi[a] - o) * inv;
    if (ta > tb)
    {
      const float s = ta;
      ta = tb;
      tb = s;
    }
    // A NaN bound (0 * inf from a denormal direction) leaves the interval as it was.
    r.t0 = maxf(ta, r.t0);
    r.t1 = minf(tb, r.t1);
  }
  return r.empty() ? Interval{} : r;
}

/// The Amanatides–Woo voxel walk over cells [i, i+1] of a grid of `cells` cells per
/// axis. Its state lives in the caller (no allocation per ray); `next` yields the cells
/// in ray order with the parameter interval the ray spends in each.
struct CellWalk
{
  glm::ivec3 cell{ 0 }, step{ 0 }, cells{ 0 };
  glm::vec3 origin{ 0.0f }, tNext{ kFar }, invDir{ 0.0f };
  float t = 0.0f, tEnd = -1.0f;
  bool done = true;

  PBVR_HOSTDEV void begin(const Ray& ray, Interval span, glm::ivec3 cellCount)
  {
    origin = ray.origin;
    cells = cellCount;
    done = span.empty();
    if (done)
      return;
    t = span.t0;
    tEnd = span.t1;
    const glm::vec3 p = ray.at(t);
    for (int a = 0; a < 3; ++a)
    {
      const float d = ray.dir[a];
      cell[a] = cellIndex(p[a], cells[a]);
      step[a] = d > 0.0f ? 1 : (d < 0.0f ? -1 : 0);
      if (step[a] == 0)
      {
        tNext[a] = kFar;
        invDir[a] = 0.0f;
      }
      else
      {
        invDir[a] = 1.0f / d;
        tNext[a] = boundaryT(a);
      }
    }
  }

  /// Yields the next cell and its interval [tIn, tOut]; false when the walk is over.
  PBVR_FORCEINLINE PBVR_HOSTDEV bool next(glm::ivec3& outCell, float& tIn, float& tOut)
  {
    if (done)
      return false;
    const int a = (tNext.x <= tNext.y && tNext.x <= tNext.z) ? 0 : (tNext.y <= tNext.z ? 1 : 2);
    outCell = cell;
    tIn = t;
    // Rounding can put a boundary a hair before t: report an empty stay, never a
    // negative one.
    tOut = maxf(t, minf(tNext[a], tEnd));
    t = tOut;
    if (tOut >= tEnd || step[a] == 0)
    {
      done = true;
      return true;
    }
    cell[a] += step[a];
    if (cell[a] < 0 || cell[a] >= cells[a])
      done = true;
    else
      tNext[a] = boundaryT(a);
    return true;
  }

  /// Leaves the box of cells [lo, hi) in one move, to the state that calling `next` until
  /// the walk is outside the box (or over) would reach, to the bit; nothing when the walk's
  /// next cell is already outside. The walk takes the smallest (boundary t, axis) first,
  /// each axis' boundaries come in increasing t, and a boundary's t depends only on its
  /// index (boundaryT), so the box is left through the face of smallest (t, axis), and
  /// every other axis has crossed exactly its boundaries that sort before it. [lo, hi)
  /// must lie in the grid. An infinite 1/d (a denormal direction) could turn a boundary's
  /// t into NaN, which has no order: such a walk steps cell by cell instead.
  PBVR_HOSTDEV void leaveBox(glm::ivec3 lo, glm::ivec3 hi)
  {
    auto inBox = [&] { return glm::all(glm::greaterThanEqual(cell, lo)) && glm::all(glm::lessThan(cell, hi)); };
    if (done || !inBox())
      return;
    if (!(fabsf(invDir.x) < kFar && fabsf(invDir.y) < kFar && fabsf(invDir.z) < kFar))
    {
      glm::ivec3 c;
      float tIn, tOut;
      while (!done && inBox())
        next(c, tIn, tOut);
      return;
    }
    glm::vec3 exit;
    for (int a = 0; a < 3; ++a)
      exit[a] = step[a] == 0 ? kFar : (float(step[a] > 0 ? hi[a] : lo[a]) - origin[a]) * invDir[a];
    const int e = (exit.x <= exit.y && exit.x <= exit.z) ? 0 : (exit.y <= exit.z ? 1 : 2);
    // Where the walk would end inside the box, nothing after the box matters: it is done.
    t = maxf(t, minf(exit[e], tEnd));
    if (t >= tEnd || step[e] == 0)
    {
      done = true;
      return;
    }
    for (int a = 0; a < 3; ++a)
      if (a != e && step[a] != 0)
        crossBefore(a, exit[e], a < e);
    cell[e] = step[e] > 0 ? hi[e] : lo[e] - 1;
    if (cell[e] < 0 || cell[e] >= cells[e])
      done = true;
    else
      tNext[e] = boundaryT(e);
  }

  /// Moves axis a past each of its boundaries whose t comes before x (at x too, where
  /// `tieFirst`), as stepping does one boundary at a time. The boundaries' t grow with
  /// their index, so those crossed are a prefix. Its length is estimated from the point
  /// at x and then corrected against boundaryT itself, so the result is stepping's to the
  /// bit; boxes of the clearance map are tens of cells across, and stepping through them
  /// cost a mispredicted loop exit per axis and an iteration per cell.
  PBVR_FORCEINLINE PBVR_HOSTDEV void crossBefore(int a, float x, bool tieFirst)
  {
    auto before = [&](float tb) { return tb < x || (tb == x && tieFirst); };
    if (!before(tNext[a]))
      return;
    auto boundaryAt = [&](int j) { return boundaryT(a, cell[a] + step[a] * j); };
    // k boundaries are crossed: at least one (tested above), and where the second is
    // too, as many as the cell of axis a that holds the ray's point at x is ahead of
    // cell[a], corrected: fewer while the estimate's last is not crossed, more while the
    // next one is.
    int k = 1;
    float tb = boundaryAt(1);
    if (before(tb))
    {
      const float q = origin[a] + x / invDir[a];
      const float ahead = step[a] > 0 ? q - float(cell[a]) : float(cell[a]) + 1.0f - q;
      k = int(clampf(ahead, 2.0f, float(cells[a] + 1)));
      while (k > 2 && !before(boundaryAt(k - 1)))
        --k;
      tb = boundaryAt(k);
      while (before(tb))
        tb = boundaryAt(++k);
    }
    cell[a] += step[a] * k;
    tNext[a] = tb;
  }

  // Each boundary is computed from the origin, not accumulated by adding 1/|d| per
  // cell, so the error does not grow with the length of the walk.
  PBVR_HOSTDEV float boundaryT(int a) const { return boundaryT(a, cell[a]); }

  /// The t at which the walk leaves cell c of axis a.
  PBVR_HOSTDEV float boundaryT(int a, int c) const
  {
    const float boundary = float(c + (step[a] > 0 ? 1 : 0));
    return (boundary - origin[a]) * invDir[a];
  }
};

} // namespace pbvr
