// Variance bricking (paper 4.5): per-brick value range and variance, and the step size
// each brick gives sparse and local traversal.
#pragma once

#include "pbvr/Config.h"
#include "pbvr/Ray.h"

namespace pbvr
{

/// Statistics of one brick. A brick of size B covers the cells [b B, (b+1) B) of each
/// axis, so its voxels are [b B, (b+1) B] *inclusive*: every voxel that the trilinear
/// interpolant inside the brick reads. The interpolant is a convex combination of those
/// voxels, so inside the brick it never leaves [min, max]: a brick whose range excludes
/// the isovalue cannot contain the surface and is skipped without a sample.
struct BrickStatistics
{
  float min = 0.0f;      ///< rounded down to float (conservative for every source type)
  float max = 0.0f;      ///< rounded up to float
  float variance = 0.0f; ///< population variance of the brick's finite voxels (Eq. 1)
  float dt = 1.0f;       ///< step in index units from kappaFromVariance
};

/// Range test shared by every "does the isovalue lie between these values" question
/// (cells, brackets, bricks); accepts both orders (PAPER.md note 4). NaN never contains.
template <class Real>
PBVR_HOSTDEV inline bool containsIso(Real a, Real b, Real iso)
{
  return (a <= iso && iso <= b) || (b <= iso && iso <= a);
}

/// Eq. 2, read as the linear map of PAPER.md note 1:
///   kappa = kappaMin + (v - vMin) (kappaMax - kappaMin) / (vMax - vMin).
/// When every brick has the same variance (vMax == vMin) there is nothing to rank: the
/// most careful step, kappaMax, is used.
PBVR_HOSTDEV inline float kappaFromVariance(float v, float vMin, float vMax, float kappaMin, float kappaMax)
{
  if (!(vMax > vMin))
    return kappaMax;
  const float s = clampf((v - vMin) / (vMax - vMin), 0.0f, 1.0f);
  return kappaMin + s * (kappaMax - kappaMin);
}

/// The paper's dt = min(dx, dy, dz) / kappa. Traversal runs in index space, where the
/// spacing is one voxel on every axis, so the step is 1/kappa voxels: at most 1/kappa
/// voxels along any axis, whatever the physical spacing.
PBVR_HOSTDEV inline float stepFromKappa(float kappa)
{
  return 1.0f / kappa;
}

/// The value range of a region: a block of kRegionBricks^3 bricks (fewer at the volume's
/// far faces). It holds every range of its bricks, so where it excludes the isovalue so
/// does each of them, and a walk leaves the whole region in one move (CellWalk::leaveBox)
/// instead of brick by brick: empty space costs a walk per region, not per brick.
struct BrickRange
{
  float min = 0.0f; ///< NaN when no brick of the region has a finite voxel
  float max = 0.0f;
};

constexpr int kRegionBricks = 4;

/// The largest clearance a map stores (BrickGrid::clearance): a brick this far or
/// farther from every brick that may hold the isovalue.
constexpr int kClearanceMax = 255;

/// The side, in cells, of the blocks that the CPU backend draws its ray fronts from
/// (brickFrontsOf): half a brick of the default size, so that a ray starts at the part of
/// a brick that may hold the isovalue, not at the brick. Finer blocks would start the rays
/// later still, but their drawing would cost more than the walk it saves.
constexpr int kFrontBlock = 4;

/// A block of FrontBlocks::shell and its faces whose neighbour cannot hold the isovalue
/// (or lies outside the grid): bit 2a + s for axis a, s = 0 the low side.
struct FrontShellBlock
{
  glm::ivec3 block{ 0 };
  uint32_t faces = 0;
};

/// The shell's blocks (FrontShellBlock) grouped by the brick of the grid that holds each
/// block's low corner: the cells [lo, hi) of the union of their boxes and the union of
/// their faces. The backs are drawn from these, one rectangle a brick rather than a block:
/// a block's back is already its brick's, and the rectangles' count is the drawing's cost.
struct FrontShellBrick
{
  glm::ivec3 lo{ 0 }, hi{ 0 };
  uint32_t faces = 0;
};

/// The value ranges of the blocks of kFrontBlock^3 cells, x fastest: block b covers the
/// cells [b kFrontBlock, (b+1) kFrontBlock) of each axis and its range holds every voxel
/// they read, as a brick's does (NaN where none is finite).
struct FrontBlocks
{
  const BrickRange* ranges = nullptr;
  glm::ivec3 count{ 0 }; ///< blocks per axis
  glm::ivec3 cells{ 0 }; ///< cells per axis of the volume
  /// For the isovalue shellIso only (VolumeBricks::updateFrontShell), in index order: the
  /// blocks that may hold it and have a face whose neighbour cannot. No ray enters any
  /// other block from outside every block that may hold the isovalue, unless it starts
  /// inside it.
  const FrontShellBlock* shell = nullptr;
  size_t shellSize = 0;
  /// The shell grouped by brick (FrontShellBrick), in the order of their first blocks.
  const FrontShellBrick* shellBricks = nullptr;
  size_t shellBrickCount = 0;
  float shellIso = 0.0f;
  bool hasShell = false; ///< false where none was made

  int64_t indexOf(glm::ivec3 b) const
  {
    return int64_t(b.x) + int64_t(count.x) * (int64_t(b.y) + int64_t(count.y) * int64_t(b.z));
  }
};

/// A read-only view of the brick grid, as the per-pixel code sees it (host or device).
struct BrickGrid
{
  const BrickStatistics* bricks = nullptr;
  glm::ivec3 count{ 0 };     ///< bricks per axis
  int size = 8;              ///< cells per brick edge
  glm::ivec3 cells{ 0 };     ///< cells per axis of the volume
  const BrickRange* regions = nullptr; ///< optional: without them every brick is walked
  glm::ivec3 regionCount{ 0 };
  /// Optional, for the isovalue clearanceIso only: each brick's chessboard distance, in
  /// bricks, to the nearest brick that may hold that isovalue (0 for such a brick, at most
  /// kClearanceMax). Every brick within clearance - 1 of a brick cannot hold it either.
  const uint8_t* clearance = nullptr;
  float clearanceIso = 0.0f;

  PBVR_HOSTDEV int64_t indexOf(glm::ivec3 b) const
  {
    return int64_t(b.x) + int64_t(count.x) * (int64_t(b.y) + int64_t(count.y) * int64_t(b.z));
  }

  /// Whether brick b's region cannot hold the isovalue; then [lo, hi) receives the
  /// region's bricks.
  PBVR_FORCEINLINE PBVR_HOSTDEV bool regionEmpty(glm::ivec3 b, float iso, glm::ivec3& lo, glm::ivec3& hi) const
  {
    if (!regions)
      return false;
    const glm::ivec3 r = b / kRegionBricks;
    const BrickRange& range =
      regions[int64_t(r.x) + int64_t(regionCount.x) * (int64_t(r.y) + int64_t(regionCount.y) * int64_t(r.z))];
    if (containsIso(range.min, range.max, iso))
      return false;
    lo = r * kRegionBricks;
    hi = glm::min(lo + kRegionBricks, count);
    return true;
  }

  /// Whether brick b, which cannot hold the isovalue, lies in a box of several bricks that
  /// cannot either; then [lo, hi) receives the box. Where the clearance map is known for
  /// this isovalue it gives the cube of bricks around b that is empty, at least 3 bricks
  /// across (proximity clouds: near the surface, where regions hold a brick that may hold
  /// it, such cubes are still several bricks across); else b's region, if it is empty.
  PBVR_FORCEINLINE PBVR_HOSTDEV bool emptyBox(glm::ivec3 b, float iso, glm::ivec3& lo, glm::ivec3& hi) const
  {
    if (clearance && iso == clearanceIso)
    {
      const int c = clearance[indexOf(b)];
      if (c >= 2)
      {
        lo = glm::max(b - (c - 1), glm::ivec3(0));
        hi = glm::min(b + c, count);
        return true;
      }
    }
    return regionEmpty(b, iso, lo, hi);
  }

  /// Brick holding cell c.
  PBVR_HOSTDEV glm::ivec3 brickOfCell(glm::ivec3 c) const { return c / size; }
};

} // namespace pbvr
