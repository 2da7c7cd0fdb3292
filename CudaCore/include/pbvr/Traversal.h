// The three traversals of the paper and the hit refinement they share:
//  - fullTraversal   (4.2): Amanatides–Woo over every cell, hit solved inside the cell;
//  - sparseTraversal (4.3, Algorithm 2): steps of the brick's dt, bisection refinement;
//  - localTraversal  (4.4, as the text describes it): two sparse walks from the
//    predicted t, one toward the eye and one away, until one finds the surface or both
//    leave the volume.
// Sparse and local traversal skip bricks whose range excludes the isovalue without
// taking a sample there.
#pragma once

#include "pbvr/Bricks.h"
#include "pbvr/Config.h"
#include "pbvr/Ray.h"
#include "pbvr/Volume.h"

namespace pbvr
{

enum class IntersectionMode : uint8_t
{
  Linear, ///< Appendix A.1: the field is taken as linear between cell entry and exit
  Exact   ///< the trilinear interpolant along the ray (a cubic) is solved in each cell
};

/// Work done for one ray. `samples` counts trilinear evaluations of the field (each
/// reads 8 voxels); `cells` counts cells whose 8 corners full traversal read.
struct TraversalCounters
{
  uint32_t samples = 0;
  uint32_t cells = 0;
  uint32_t bricksSkipped = 0;
};

/// Result of a traversal: `hit` false means the ray missed the surface.
struct TraversalResult
{
  float t = -1.0f;
  bool hit = false;
};

/// Appendix A.1: the root of the line through (ta, fa) and (tb, fb), where f is the field
/// minus the isovalue and fa, fb do not have the same strict sign. A plateau exactly at
/// the isovalue (fa == fb == 0, where the printed formula divides by zero, PAPER.md
/// note 5) is defined to be hit where the ray enters it: at ta.
template <class Real>
PBVR_HOSTDEV inline float linearRoot(float ta, float tb, Real fa, Real fb)
{
  if (fa == fb)
    return ta;
  const float s = float(fa / (fa - fb));
  return ta + (tb - ta) * clampf(s, 0.0f, 1.0f);
}

/// A bracket [ta, tb] (ta < tb, ta nearer the eye) with field-minus-iso at its ends.
template <class Real>
struct Bracket
{
  float ta, tb;
  Real fa, fb;
};

/// Bisection on the sampled field inside a bracket that contains the isovalue, then the
/// linear solve of A.1 in the final sub-bracket (free: both ends are known). After n
/// iterations the result lies in a sub-bracket of width (tb - ta) / 2^n that contains a
/// root of the trilinear field along the ray. The near half is tested first, so where it
/// changes sign its root is kept over one in the far half (two roots inside one half
/// cancel and are not seen: a bracket is no finer than its step).
/// With `step` > 0, the step of the walk the bracket comes from, bisection stops once the
/// sub-bracket is no wider than step / 2^n, what a full step's bracket is refined to: a
/// bracket that a brick's end or a walk's pivot cut short needs fewer samples for the
/// same bound on the error.
template <class V>
PBVR_HOSTDEV float refineBisection(const V& vol, const Ray& ray, Bracket<typename V::Real> b, typename V::Real iso,
  int iterations, TraversalCounters& n, float step = 0.0f)
{
  using Real = typename V::Real;
  const float width = step / float(1u << iterations); // exact: iterations <= 30 (validate)
  for (int i = 0; i < iterations && b.tb - b.ta > width; ++i)
  {
    const float tm = 0.5f * (b.ta + b.tb);
    const Real fm = vol.sample(ray.at(tm)) - iso;
    ++n.samples;
    if (containsIso(b.fa, fm, Real(0)))
    {
      b.tb = tm;
      b.fb = fm;
    }
    else
    {
      b.ta = tm;
      b.fa = fm;
    }
  }
  return linearRoot(b.ta, b.tb, b.fa, b.fb);
}

/// First root in [0, 1] of the cubic g(u) given by its values at u = 0, 1/3, 2/3, 1.
/// The trilinear field restricted to a line is exactly cubic, so four evaluations from
/// the cell's corners determine it (no per-axis expansion needed). The interval is split
/// at the cubic's extrema, where it is monotone, and the first piece with a sign change
/// is bisected. Returns -1 when g has no root in [0, 1].
template <class Real>
PBVR_HOSTDEV inline float firstCubicRoot(const Real g[4])
{
  // Monomial coefficients of the interpolating cubic through the four values.
  const Real A = Real(4.5) * (-g[0] + Real(3) * g[1] - Real(3) * g[2] + g[3]);
  const Real B = Real(4.5) * (Real(2) * g[0] - Real(5) * g[1] + Real(4) * g[2] - g[3]);
  const Real C = Real(-5.5) * g[0] + Real(9) * g[1] - Real(4.5) * g[2] + g[3];
  const Real D = g[0];
  auto eval = [&](Real u) { return ((A * u + B) * u + C) * u + D; };

  // Extrema: roots of 3A u^2 + 2B u + C in (0, 1), sorted.
  Real split[4] = { Real(0), Real(1), Real(1), Real(1) };
  int ns = 1;
  const Real qa = Real(3) * A, qb = Real(2) * B, qc = C;
  const Real scale = fabs(qa) + fabs(qb) + fabs(qc);
  if (scale > Real(0))
  {
    if (fabs(qa) <= Real(1e-6) * scale)
    {
      if (qb != Real(0))
        split[ns++] = -qc / qb;
    }
    else
    {
      const Real disc = qb * qb - Real(4) * qa * qc;
      if (disc >= Real(0))
      {
        // Numerically stable pair of roots.
        const Real q = Real(-0.5) * (qb + (qb >= Real(0) ? sqrt(disc) : -sqrt(disc)));
        split[ns++] = q / qa;
        if (q != Real(0))
          split[ns++] = qc / q;
      }
    }
  }
  // Keep the extrema inside (0, 1), in increasing order, then close with 1.
  Real u[4];
  int nu = 0;
  u[nu++] = Real(0);
  for (int i = 1; i < ns; ++i)
    if (split[i] > Real(0) && split[i] < Real(1))
      u[nu++] = split[i];
  if (nu == 3 && u[1] > u[2])
  {
    const Real s = u[1];
    u[1] = u[2];
    u[2] = s;
  }
  u[nu++] = Real(1);

  // The ends take the given values: the monomial form rounds at u = 1, and could turn a
  // root at (or within rounding of) the cell's exit into a miss here and in the next cell.
  Real a = u[0], fa = g[0];
  for (int i = 1; i < nu; ++i)
  {
    Real b = u[i], fb = i == nu - 1 ? g[3] : eval(b);
    if (containsIso(fa, fb, Real(0)))
    {
      // Monotone piece with a sign change: Newton's method on the cubic from the chord's
      // root, kept inside the bracket (a step that would leave it or not halve it is a
      // bisection instead). Near a simple root it converges in 3-5 evaluations where 24
      // bisections took 24; a flat (multiple) root falls back to bisection.
      if (fa == Real(0) || fb == Real(0))
        return fa == Real(0) ? float(a) : float(b);
      auto slope = [&](Real v) { return (Real(3) * A * v + Real(2) * B) * v + C; };
      Real m = a + (b - a) * (fa / (fa - fb));
      for (int k = 0; k < 24 && m > a && m < b; ++k)
      {
        const Real fm = eval(m);
        if (fm == Real(0))
          break;
        if (containsIso(fa, fm, Real(0)))
        {
          b = m;
          fb = fm;
        }
        else
        {
          a = m;
          fa = fm;
        }
        const Real step = fm / slope(m);
        const Real next = m - step;
        const bool newton = next > a && next < b && fabs(step) < Real(0.5) * (b - a);
        if (newton && fabs(step) <= Real(1e-7))
          return float(next);
        m = newton ? next : Real(0.5) * (a + b);
      }
      return m > a && m < b ? float(m) : linearRoot(float(a), float(b), fa, fb);
    }
    a = b;
    fa = fb;
  }
  return -1.0f;
}

/// Whether the trilinear field of a cell with corners `c` stays on one side of the
/// isovalue along a segment from cell-local point a to a + d, given its values minus iso
/// at the ends, g0 and g3, of one strict sign. The field along the segment is a cubic g(u)
/// whose second derivative is 2 (dx dy fxy + dx dz fxz + dy dz fyz): the trilinear field
/// has no pure second derivatives, and each mixed one is linear across the cell, so its
/// largest magnitude is at one of the cell's two faces. g therefore lies within
/// max|g''| / 8 of the chord from g0 to g3. A conservative test: where it fails the
/// cubic is solved. The margin covers the rounding of the cubic's own evaluation, so the
/// test rejects no cell that the solve would have found a root in.
template <class Real>
PBVR_HOSTDEV inline bool cubicCannotReachZero(const Real c[8], glm::vec3 d, Real g0, Real g3, Real iso)
{
  // (A NaN corner: the solve finds no root in such a cell either, whatever this says.)
  auto larger = [](Real a, Real b) { return a > b ? a : b; };
  const Real mxy = larger(fabs(c[0] - c[1] - c[2] + c[3]), fabs(c[4] - c[5] - c[6] + c[7]));
  const Real mxz = larger(fabs(c[0] - c[1] - c[4] + c[5]), fabs(c[2] - c[3] - c[6] + c[7]));
  const Real myz = larger(fabs(c[0] - c[2] - c[4] + c[6]), fabs(c[1] - c[3] - c[5] + c[7]));
  const Real bend = Real(0.25) * (fabs(Real(d.x) * Real(d.y)) * mxy + fabs(Real(d.x) * Real(d.z)) * mxz +
                                   fabs(Real(d.y) * Real(d.z)) * myz);
  Real scale = fabs(iso);
  for (int i = 0; i < 8; ++i)
    scale = larger(fabs(c[i]), scale);
  const Real reach = bend + Real(1e-4) * scale;
  return fabs(g0) > reach && fabs(g3) > reach;
}

/// Solves for the surface inside one cell crossed on [tIn, tOut], given the cell's raw
/// corner values. Returns the hit t, or a negative value when the cell holds none.
/// `fPrevExit`, when given, is the field minus iso at tIn as the previous cell evaluated
/// it: where it and this cell's own value there straddle the isovalue, the root lies on
/// the face between them and tIn is returned. `fExit`, when given, receives this cell's
/// value at tOut.
template <class Real>
PBVR_HOSTDEV inline float solveInCell(const Real c[8], glm::vec3 cellOrigin, const Ray& ray, float tIn, float tOut,
  Real iso, IntersectionMode mode, const Real* fPrevExit = nullptr, Real* fExit = nullptr)
{
  const glm::vec3 a = glm::clamp(ray.at(tIn) - cellOrigin, 0.0f, 1.0f);
  const glm::vec3 b = glm::clamp(ray.at(tOut) - cellOrigin, 0.0f, 1.0f);
  if (mode == IntersectionMode::Exact)
  {
    Real g[4];
    auto at = [&](int k) { return trilinear(c, a + (float(k) / 3.0f) * (b - a)) - iso; };
    g[0] = at(0);
    g[3] = at(3);
    if (fExit)
      *fExit = g[3];
    if (fPrevExit && containsIso(*fPrevExit, g[0], Real(0)))
      return tIn;
    // Most cells whose corners straddle the isovalue are not crossed by the ray: both
    // ends on one side, and the cubic cannot bend back to the isovalue between them.
    if (!containsIso(g[0], g[3], Real(0)) && cubicCannotReachZero(c, b - a, g[0], g[3], iso))
      return -1.0f;
    g[1] = at(1);
    g[2] = at(2);
    const float u = firstCubicRoot(g);
    return u < 0.0f ? -1.0f : tIn + u * (tOut - tIn);
  }
  const Real fin = trilinear(c, a) - iso, fout = trilinear(c, b) - iso;
  if (fExit)
    *fExit = fout;
  if (fPrevExit && containsIso(*fPrevExit, fin, Real(0)))
    return tIn;
  if (!containsIso(fin, fout, Real(0)))
    return -1.0f;
  return linearRoot(tIn, tOut, fin, fout);
}

/// Full traversal (4.2): every cell the ray crosses, in order, is tested; the first cell
/// whose corner range holds the isovalue and whose in-cell solve succeeds gives the hit.
/// With `grid`, the cells of a brick whose range excludes the isovalue are passed in one
/// move (CellWalk::leaveBox) without reading their corners: a cell's corners are voxels
/// of its brick, so its range lies in the brick's and the test below would reject it
/// anyway; a box of such bricks (BrickGrid::emptyBox: a region, or a cube of the
/// clearance map) is passed in one move too.
/// The result is the same to the bit; only the reads and steps are saved.
template <class V>
PBVR_HOSTDEV TraversalResult fullTraversal(const V& vol, const Ray& ray, Interval span, typename V::Real iso,
  IntersectionMode mode, TraversalCounters& n, const BrickGrid* grid = nullptr)
{
  using Real = typename V::Real;
  // The current brick's cells, [brickLo, brickHi): the brick is looked up (three integer
  // divisions) only when the walk leaves it, not for every cell.
  glm::ivec3 brickLo{ 0 }, brickHi{ 0 };
  bool brickEmpty = false;
  CellWalk walk;
  walk.begin(ray, span, vol.cellCount());
  glm::ivec3 cell;
  float tIn, tOut;
  // Each cell clamps the point where the ray crosses a face into itself, so the two
  // cells that share the face evaluate it at points a rounding apart (t's ulp is 3e-5 at
  // t = 300). A root within that of the face can then read as above the isovalue in one
  // cell and below it in the next and be lost in both (pinholes in headsq at 500 that
  // sparse traversal, which samples each point once, did not have); the previous cell's
  // exit value is passed on so that this straddle is seen as the hit on the face.
  Real fFace = Real(0);
  bool faceKnown = false;
  while (walk.next(cell, tIn, tOut))
  {
    if (grid)
    {
      if (glm::any(glm::lessThan(cell, brickLo)) || glm::any(glm::greaterThanEqual(cell, brickHi)))
      {
        const glm::ivec3 b = grid->brickOfCell(cell);
        brickLo = b * grid->size;
        brickHi = brickLo + grid->size;
        const BrickStatistics& st = grid->bricks[grid->indexOf(b)];
        brickEmpty = !containsIso(st.min, st.max, float(iso));
        n.bricksSkipped += brickEmpty;
        glm::ivec3 lo, hi;
        if (brickEmpty && grid->emptyBox(b, float(iso), lo, hi))
        {
          walk.leaveBox(lo * grid->size, glm::min(hi * grid->size, walk.cells));
          brickHi = brickLo; // no brick is current: the next cell looks its brick up
          faceKnown = false;
          continue;
        }
      }
      if (brickEmpty)
      {
        // The rest of the brick's cells are passed in one move, not one by one.
        walk.leaveBox(brickLo, glm::min(brickHi, walk.cells));
        faceKnown = false;
        continue;
      }
    }
    Real c[8], lo, hi;
    vol.cellCorners(cell, c, lo, hi);
    ++n.cells;
    if (!containsIso(lo, hi, iso))
    {
      faceKnown = false;
      continue;
    }
    Real fExit;
    const float t = solveInCell(c, glm::vec3(cell), ray, tIn, tOut, iso, mode, faceKnown ? &fFace : nullptr, &fExit);
    if (t >= 0.0f)
      return { t, true };
    fFace = fExit;
    faceKnown = true;
  }
  return {};
}

/// One sparse walk along the ray from `from` toward `to` (direction s = +1 away from the
/// eye, -1 toward it). The bricks are visited in ray order by the same Amanatides–Woo walk
/// as the cells, on the brick grid; a brick that cannot hold the isovalue is crossed
/// without a sample, and a box of such bricks (BrickGrid::emptyBox) in one move (the
/// walk's state after it is the brick-by-brick walk's, to the bit). Inside a brick each
/// step yields a bracket of at most the brick's dt that never reaches past the brick, so
/// every sample lies in a brick that may hold the surface.
template <class V>
struct SparseWalk
{
  using Real = typename V::Real;

  float t = 0.0f, tEnd = 0.0f, s = 1.0f;
  float tStart = 0.0f;    ///< where the walk began: brick-walk parameter u = s (t - tStart)
  float tBrickEnd = 0.0f; ///< where the current brick is left, along s
  float dt = 1.0f;
  /// A t the walk takes a sample at (a step that would pass it ends there), where it lies in a
  /// brick that may hold the isovalue; none by default (begin). Walks away from the eye only.
  float pivot = -kFar;
  Real f = Real(0);       ///< field minus iso at t, valid when hasSample
  bool hasSample = false, inBrick = false, done = true;
  CellWalk bricks;

  /// The field at the walk's start point is already known (another walk sampled it
  /// there): it is not sampled again. Call after begin.
  PBVR_HOSTDEV void startWith(Real fStart)
  {
    f = fStart;
    hasSample = true;
  }

  PBVR_HOSTDEV void begin(const Ray& ray, const BrickGrid& grid, float from, float to, float direction)
  {
    t = tStart = from;
    tEnd = to;
    pivot = -kFar;
    s = direction;
    hasSample = inBrick = false;
    done = !(s * (tEnd - t) > 0.0f);
    if (done)
      return;
    // In brick units the walk's ray starts at ray(from) and runs along s dir / size: its
    // parameter is the distance walked, in the ray's own units.
    Ray r;
    const float inv = 1.0f / float(grid.size);
    r.origin = ray.at(from) * inv;
    r.dir = (s * inv) * ray.dir;
    bricks.begin(r, Interval{ 0.0f, s * (to - from) }, grid.count);
  }

  /// Advances one step; false when the walk has left its span.
  PBVR_FORCEINLINE PBVR_HOSTDEV bool step(const V& vol, const BrickGrid& grid, const Ray& ray, Real iso,
    Bracket<Real>& out, TraversalCounters& n)
  {
    while (!done)
    {
      if (!inBrick && !enterBrick(grid, iso, n))
        continue;
      if (!hasSample)
      {
        f = vol.sample(ray.at(t)) - iso;
        ++n.samples;
        hasSample = true;
      }
      float tn = t + s * dt;
      // Never past the brick; and where float resolution at t swallows dt (t + dt == t,
      // only for t far beyond any volume's size) finish the brick in one step.
      if (s * (tn - tBrickEnd) >= 0.0f || tn == t)
      {
        tn = tBrickEnd;
        inBrick = false;
      }
      if (t < pivot && tn > pivot)
      {
        tn = pivot;
        inBrick = true;
      }
      const Real fn = vol.sample(ray.at(tn)) - iso;
      ++n.samples;
      if (s > 0.0f)
        out = { t, tn, f, fn };
      else
        out = { tn, t, fn, f };
      f = fn;
      t = tn;
      if (!(s * (tEnd - t) > 0.0f))
        done = true;
      return true;
    }
    return false;
  }

private:
  // Takes the next brick along the walk. Returns false when it was crossed without a
  // sample (it cannot hold the isovalue, or the walk only touches it) or the walk is over.
  PBVR_FORCEINLINE PBVR_HOSTDEV bool enterBrick(const BrickGrid& grid, Real iso, TraversalCounters& n)
  {
    glm::ivec3 b;
    float uIn, uOut;
    if (!bricks.next(b, uIn, uOut))
    {
      done = true;
      return false;
    }
    const BrickStatistics& st = grid.bricks[grid.indexOf(b)];
    if (!containsIso(st.min, st.max, float(iso)))
    {
      ++n.bricksSkipped;
      hasSample = false;
      glm::ivec3 lo, hi;
      if (grid.emptyBox(b, float(iso), lo, hi))
      {
        bricks.leaveBox(lo, hi);
        uOut = bricks.t; // where the last brick of the box is left, as stepping would
      }
      t = tStart + s * uOut;
    }
    else if (uOut > uIn)
    {
      tBrickEnd = tStart + s * uOut;
      dt = st.dt;
      inBrick = true;
    }
    // A zero-length stay (the walk touches the brick at an edge or corner) takes no
    // sample and keeps the last one, which lies on the shared boundary.
    if (!(s * (tEnd - t) > 0.0f))
      done = true;
    return inBrick;
  }
};

/// A visible span of zero length (a ray that only touches the box, or a volume with no
/// thickness along the ray) is one point: it is hit when the field there is exactly the
/// isovalue, as full traversal decides for its one cell of zero length. Sparse and local
/// walks need a span of positive length, so they hand such a span here.
template <class V>
PBVR_HOSTDEV TraversalResult pointSpan(const V& vol, const Ray& ray, float t, typename V::Real iso, TraversalCounters& n)
{
  ++n.samples;
  if (vol.sample(ray.at(t)) == iso)
    return { t, true };
  return {};
}

/// Steps `walk` to its first bracket that holds the isovalue and refines the hit there;
/// a miss when the walk ends without one.
template <class V>
PBVR_HOSTDEV TraversalResult firstCrossing(SparseWalk<V>& walk, const V& vol, const BrickGrid& grid, const Ray& ray,
  typename V::Real iso, int refineIterations, TraversalCounters& n)
{
  Bracket<typename V::Real> b;
  while (walk.step(vol, grid, ray, iso, b, n))
    if (containsIso(b.fa, b.fb, typename V::Real(0)))
      return { refineBisection(vol, ray, b, iso, refineIterations, n, walk.dt), true };
  return {};
}

/// Sparse traversal (Algorithm 2) with brick skipping and bisection refinement.
template <class V>
PBVR_HOSTDEV TraversalResult sparseTraversal(const V& vol, const BrickGrid& grid, const Ray& ray, Interval span,
  typename V::Real iso, int refineIterations, TraversalCounters& n)
{
  if (span.empty())
    return {};
  if (!(span.t1 > span.t0))
    return pointSpan(vol, ray, span.t0, iso, n);
  SparseWalk<V> walk;
  walk.begin(ray, grid, span.t0, span.t1, 1.0f);
  return firstCrossing(walk, vol, grid, ray, iso, refineIterations, n);
}

/// How far beyond the predicted t local traversal pivots, in voxels: well below the
/// thinnest feature a trilinear field resolves, well above float rounding of t.
constexpr float kLocalPivotOffset = 0.05f;

/// Certified local traversal: the ray from the span's start is searched by one sparse
/// walk that takes a sample at the pivot tp and goes on past it to the span's end. Its
/// first bracket is the nearest crossing its steps see, so a nearer surface than the
/// predicted one (Fig. 5) is found at once; the sample at tp keeps a feature thinner than
/// a step, which the last frame found there, from being stepped over. Certifying a hit
/// costs a walk from the start to it anyway, and that walk reaches the crossing that local
/// traversal's two walks around tp would have found first, so they are not taken.
template <class V>
PBVR_HOSTDEV TraversalResult certifiedLocalTraversal(const V& vol, const BrickGrid& grid, const Ray& ray,
  Interval span, float tp, typename V::Real iso, int refineIterations, TraversalCounters& n)
{
  SparseWalk<V> walk;
  walk.begin(ray, grid, span.t0, span.t1, 1.0f);
  walk.pivot = tp;
  return firstCrossing(walk, vol, grid, ray, iso, refineIterations, n);
}

/// certifiedLocalTraversal with `cells`, a part of the ray before tp, searched cell by
/// cell (fullTraversal) instead of by steps: where a neighbouring pixel's ray found a
/// surface that may be thinner than a step (TraversalSettings::searchNeighbourDepths).
/// Kept out of line: few pixels take it, and inlined into the per-pixel function it made
/// GCC stop inlining the walks that every pixel takes (predicted frames 5-9 % slower).
template <class V>
PBVR_NOINLINE PBVR_HOSTDEV TraversalResult certifiedLocalTraversalWithCells(const V& vol, const BrickGrid& grid,
  const Ray& ray, Interval span, float tp, typename V::Real iso, int refineIterations, TraversalCounters& n,
  Interval cells, IntersectionMode mode)
{
  // An empty `cells`, or one that lies wholly outside [span.t0, tp], clips to nothing.
  const float c0 = maxf(cells.t0, span.t0), c1 = minf(cells.t1, tp);
  if (!(c1 > c0))
    return certifiedLocalTraversal(vol, grid, ray, span, tp, iso, refineIterations, n);
  SparseWalk<V> front;
  front.begin(ray, grid, span.t0, c0, 1.0f);
  const TraversalResult inFront = firstCrossing(front, vol, grid, ray, iso, refineIterations, n);
  if (inFront.hit)
    return inFront;
  const TraversalResult inCells = fullTraversal(vol, ray, Interval{ c0, c1 }, iso, mode, n, &grid);
  if (inCells.hit)
    return inCells;
  return certifiedLocalTraversal(vol, grid, ray, Interval{ c1, span.t1 }, tp, iso, refineIterations, n);
}

/// Local traversal (4.4, the text rather than the printed Algorithm 3, PAPER.md note 3):
/// two sparse walks start at the predicted t (just beyond it, clamped into the span), one toward the eye
/// and one away, and advance in lockstep, one step each per round, until one brackets
/// the surface or both have left the volume.
/// Nearest-to-eye rule: of the crossings within the same distance D of the prediction,
/// the one nearer the eye wins. The backward walk steps first in each round, so its
/// crossing wins a tie; when the forward walk brackets a crossing ending at tp + D, the
/// backward walk is completed down to tp - D before the forward crossing is accepted
/// (brick boundaries shorten steps, so the two walks need not have covered the same
/// distance). A nearer surface further toward the eye than that is not seen (the
/// configuration of Fig. 5) and waits for the periodic full traversal, unless `certify`
/// is set: then the search is certifiedLocalTraversal's, which finds it (and, where
/// `cells` is not empty, certifiedLocalTraversalWithCells').
template <class V>
PBVR_HOSTDEV TraversalResult localTraversal(const V& vol, const BrickGrid& grid, const Ray& ray, Interval span,
  float tPredicted, typename V::Real iso, int refineIterations, TraversalCounters& n, bool certify = false,
  Interval cells = {}, IntersectionMode mode = IntersectionMode::Linear)
{
  using Real = typename V::Real;
  if (span.empty())
    return {};
  if (!(span.t1 > span.t0))
    return pointSpan(vol, ray, span.t0, iso, n);
  // The stored t is a crossing: the field there equals the isovalue up to rounding, so
  // its sign says nothing. The walks pivot a little beyond it, where the ray has entered
  // the surface, so the backward walk's first bracket holds the crossing even when the
  // feature is thinner than a step (pivoting exactly on it lost 2.5% of the hits of
  // bucky on an unchanged camera).
  const float tp = clampf(tPredicted + kLocalPivotOffset, span.t0, span.t1);
  if (certify)
    return cells.empty()
      ? certifiedLocalTraversal(vol, grid, ray, span, tp, iso, refineIterations, n)
      : certifiedLocalTraversalWithCells(vol, grid, ray, span, tp, iso, refineIterations, n, cells, mode);
  SparseWalk<V> back, fwd;
  back.begin(ray, grid, tp, span.t0, -1.0f);
  // The forward walk begins at its first step: most local hits are bracketed by the
  // backward walk's first step, and its set-up (a brick walk's) would be wasted there.
  bool fwdBegun = false, firstRound = true, shared = false;
  Real fAtTp = Real(0);
  Bracket<Real> found;
  float foundStep = 0.0f; // the step of the walk that found it
  bool hasFound = false;
  while (!hasFound && (!back.done || !fwdBegun || !fwd.done))
  {
    Bracket<Real> bb, bf;
    const bool backStepped = back.step(vol, grid, ray, iso, bb, n);
    if (firstRound)
    {
      // Both walks start at tp: the forward walk reuses the backward walk's sample there.
      firstRound = false;
      shared = backStepped && bb.tb == tp;
      fAtTp = shared ? bb.fb : Real(0);
    }
    if (backStepped && containsIso(bb.fa, bb.fb, Real(0)))
    {
      found = bb;
      foundStep = back.dt;
      hasFound = true;
      continue;
    }
    if (!fwdBegun)
    {
      fwdBegun = true;
      fwd.begin(ray, grid, tp, span.t1, 1.0f);
      if (shared)
        fwd.startWith(fAtTp);
    }
    if (fwd.step(vol, grid, ray, iso, bf, n) && containsIso(bf.fa, bf.fb, Real(0)))
    {
      found = bf;
      foundStep = fwd.dt;
      hasFound = true;
      const float reach = tp - (bf.tb - tp);
      while (!back.done && back.t > reach)
        if (back.step(vol, grid, ray, iso, bb, n) && containsIso(bb.fa, bb.fb, Real(0)))
        {
          found = bb;
          foundStep = back.dt;
          break;
        }
    }
  }
  if (!hasFound)
    return {};
  return { refineBisection(vol, ray, found, iso, refineIterations, n, foundStep), true };
}

} // namespace pbvr
