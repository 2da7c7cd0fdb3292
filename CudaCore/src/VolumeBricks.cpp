#include "pbvr/VolumeBricks.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <cmath>
#include <limits>
#include <new>
#include <type_traits>

namespace pbvr
{

namespace
{

// Outward rounding to float keeps the brick range conservative for every source type
// (int32 and double values need not be representable as float).
float roundDown(double v)
{
  float f = float(v);
  if (double(f) > v)
    f = std::nextafter(f, -std::numeric_limits<float>::infinity());
  return f;
}

float roundUp(double v)
{
  float f = float(v);
  if (double(f) < v)
    f = std::nextafter(f, std::numeric_limits<float>::infinity());
  return f;
}

// The least and greatest finite voxel of [lo, hi] (inclusive), compared in the native
// type (exact, as a double would be, and faster). `any` is false where none is finite.
struct VoxelRange
{
  double min = 0.0, max = 0.0;
  bool any = false;
};

template <class V>
VoxelRange voxelRange(const V& vol, glm::ivec3 lo, glm::ivec3 hi)
{
  using T = typename V::Scalar;
  // Started at the type's ends and compared without a branch per voxel (the loop runs over
  // every voxel twice, for the bricks and for the fronts' blocks). A NaN compares false
  // and never enters; the infinities are left out explicitly.
  constexpr bool real = std::is_floating_point_v<T>;
  const T top = real ? std::numeric_limits<T>::infinity() : std::numeric_limits<T>::max();
  const T bottom = real ? -std::numeric_limits<T>::infinity() : std::numeric_limits<T>::lowest();
  T mn = top, mx = bottom;
  const int64_t sx = vol.strides.x;
  for (int k = lo.z; k <= hi.z; ++k)
    for (int j = lo.y; j <= hi.y; ++j)
    {
      const T* row = vol.address({ lo.x, j, k });
      for (int i = 0; i <= hi.x - lo.x; ++i)
      {
        const T v = row[i * sx];
        if (real && !(v > bottom && v < top))
          continue;
        mn = v < mn ? v : mn;
        mx = v > mx ? v : mx;
      }
    }
  // An integer box always holds a voxel; a real one may hold none that is finite.
  return { double(mn), double(mx), !real || mn <= mx };
}

// The range of [lo, hi] rounded outward to float; NaN, which contains no isovalue, where
// no voxel is finite (an inverted range [+inf, -inf] would contain every isovalue:
// containsIso accepts both orders).
BrickRange rangeOf(const VoxelRange& r)
{
  if (!r.any)
    return { std::numeric_limits<float>::quiet_NaN(), std::numeric_limits<float>::quiet_NaN() };
  return { roundDown(r.min), roundUp(r.max) };
}

// A brick's statistics with its variance as m 4^e (`variance` m, `exponent` e): values
// beyond ~1e150 (double data) overflow the sums of squares, so those bricks are summed
// again scaled by 2^-e (exact). build() brings every variance to one common power of two
// before rounding to float; the kappa map depends only on ratios of variances, so the
// steps do not change with the scale of the data.
struct BrickMoments
{
  BrickStatistics stats;
  double variance = 0.0;
  int exponent = 0;
};

template <class V>
BrickMoments brickOf(const V& vol, glm::ivec3 b, int size)
{
  const glm::ivec3 lo = b * size;
  const glm::ivec3 hi = glm::min((b + 1) * size, vol.dims - 1);
  const VoxelRange range = voxelRange(vol, lo, hi);
  BrickMoments m;
  const BrickRange r = rangeOf(range);
  m.stats.min = r.min;
  m.stats.max = r.max;
  if (!range.any)
    return m;
  // Shifted sums (shift = first finite value) keep the variance accurate for data with
  // a large offset, such as values near 1e7 that vary by a few units.
  double shift = 0.0, sum = 0.0, sumSq = 0.0;
  int64_t n = 0;
  auto moments = [&](int exponent) {
    const double scale = std::ldexp(1.0, -exponent); // a power of two: exact products
    sum = sumSq = 0.0;
    n = 0;
    for (int k = lo.z; k <= hi.z; ++k)
      for (int j = lo.y; j <= hi.y; ++j)
        for (int i = lo.x; i <= hi.x; ++i)
        {
          // The native value: at() widens to float, which would round int32 values such
          // as 2^24 + 1.
          const double v = double(vol.native(i, j, k));
          if (!std::isfinite(v))
            continue;
          if (n == 0)
            shift = v;
          const double d = v * scale - shift * scale;
          sum += d;
          sumSq += d * d;
          ++n;
        }
  };
  moments(0);
  if (!std::isfinite(sumSq))
  {
    m.exponent = std::ilogb(std::fmax(std::fabs(range.min), std::fabs(range.max)));
    moments(m.exponent);
  }
  const double mean = sum / double(n);
  m.variance = std::fmax(0.0, sumSq / double(n) - mean * mean);
  return m;
}

} // namespace

void VolumeBricks::clear()
{
  stats_.clear();
  regions_.clear();
  blocks_.clear();
  clearance_.clear();
  clearanceValid_ = false;
  shell_.clear();
  shellBricks_.clear();
  shellValid_ = false;
  valid_ = false;
}

Status VolumeBricks::build(const VolumeDesc& volume, int brickSize)
{
  valid_ = false;
  clearanceValid_ = false;
  shellValid_ = false;
  if (!volume.data || volume.dims.x < 1 || volume.dims.y < 1 || volume.dims.z < 1)
    return Status::InvalidVolume;
  if (brickSize < 1)
    return Status::InvalidSettings;
  size_ = brickSize;
  cells_ = glm::max(volume.dims - 1, glm::ivec3(1));
  count_ = (cells_ + brickSize - 1) / brickSize;
  const int64_t total = int64_t(count_.x) * count_.y * count_.z;
  std::vector<double> variance;
  std::vector<int> exponent;
  regionCount_ = (count_ + kRegionBricks - 1) / kRegionBricks;
  blockCount_ = (cells_ + kFrontBlock - 1) / kFrontBlock;
  const int64_t blocks = int64_t(blockCount_.x) * blockCount_.y * blockCount_.z;
  try
  {
    stats_.assign(size_t(total), BrickStatistics{});
    regions_.assign(size_t(regionCount_.x) * size_t(regionCount_.y) * size_t(regionCount_.z), BrickRange{});
    blocks_.assign(size_t(blocks), BrickRange{});
    variance.assign(size_t(total), 0.0);
    exponent.assign(size_t(total), 0);
  }
  catch (const std::bad_alloc&)
  {
    stats_.clear();
    regions_.clear();
    blocks_.clear();
    return Status::OutOfMemory;
  }
  visitVolume(volume, [&](auto vol) {
    tbb::parallel_for(tbb::blocked_range<int64_t>(0, total), [&](const tbb::blocked_range<int64_t>& r) {
      for (int64_t b = r.begin(); b != r.end(); ++b)
      {
        const glm::ivec3 c(int(b % count_.x), int((b / count_.x) % count_.y), int(b / (int64_t(count_.x) * count_.y)));
        const BrickMoments m = brickOf(vol, c, brickSize);
        stats_[size_t(b)] = m.stats;
        variance[size_t(b)] = m.variance;
        exponent[size_t(b)] = m.exponent;
      }
    });
    tbb::parallel_for(tbb::blocked_range<int64_t>(0, blocks), [&](const tbb::blocked_range<int64_t>& r) {
      for (int64_t b = r.begin(); b != r.end(); ++b)
      {
        const glm::ivec3 c(int(b % blockCount_.x), int((b / blockCount_.x) % blockCount_.y),
          int(b / (int64_t(blockCount_.x) * blockCount_.y)));
        const glm::ivec3 lo = c * kFrontBlock;
        blocks_[size_t(b)] = rangeOf(voxelRange(vol, lo, glm::min(lo + kFrontBlock, vol.dims - 1)));
      }
    });
  });
  // One power of two for every brick, chosen so that the largest variance fits a float
  // with room to spare (2^100); ordinary data keeps the factor 1 and its exact values.
  double maxLog2 = -std::numeric_limits<double>::infinity();
  for (size_t b = 0; b < stats_.size(); ++b)
    if (variance[b] > 0.0)
      maxLog2 = std::fmax(maxLog2, std::log2(variance[b]) + 2.0 * exponent[b]);
  const int common = maxLog2 > 100.0 ? int(std::ceil(maxLog2)) - 100 : 0;
  for (size_t b = 0; b < stats_.size(); ++b)
    stats_[b].variance = float(std::ldexp(variance[b], 2 * exponent[b] - common));
  vMin_ = std::numeric_limits<float>::infinity();
  vMax_ = -vMin_;
  for (const BrickStatistics& s : stats_)
  {
    vMin_ = std::fmin(vMin_, s.variance);
    vMax_ = std::fmax(vMax_, s.variance);
  }
  buildRegions();
  kappaMin_ = kappaMax_ = -1.0f;
  valid_ = true;
  return Status::Ok;
}

void VolumeBricks::buildRegions()
{
  const float inf = std::numeric_limits<float>::infinity();
  for (BrickRange& r : regions_)
    r = BrickRange{ inf, -inf };
  for (int z = 0; z < count_.z; ++z)
    for (int y = 0; y < count_.y; ++y)
      for (int x = 0; x < count_.x; ++x)
      {
        const BrickStatistics& b = stats_[size_t(x + int64_t(count_.x) * (y + int64_t(count_.y) * z))];
        if (!(b.min <= b.max)) // no finite voxel: the brick holds no isovalue
          continue;
        const glm::ivec3 q = glm::ivec3(x, y, z) / kRegionBricks;
        BrickRange& r = regions_[size_t(q.x + int64_t(regionCount_.x) * (q.y + int64_t(regionCount_.y) * q.z))];
        r.min = std::fmin(r.min, b.min);
        r.max = std::fmax(r.max, b.max);
      }
  // A region of bricks without finite voxels keeps no range: NaN, which contains nothing
  // (the inverted [inf, -inf] would contain everything, containsIso accepting both orders).
  for (BrickRange& r : regions_)
    if (r.min > r.max)
      r.min = r.max = std::numeric_limits<float>::quiet_NaN();
}

void VolumeBricks::assignSteps(float kappaMin, float kappaMax)
{
  for (BrickStatistics& s : stats_)
    s.dt = stepFromKappa(kappaFromVariance(s.variance, vMin_, vMax_, kappaMin, kappaMax));
  kappaMin_ = kappaMin;
  kappaMax_ = kappaMax;
}

Status VolumeBricks::update(const VolumeDesc& volume, uint64_t dataVersion, int brickSize, float kappaMin,
  float kappaMax, bool* rebuilt)
{
  const glm::ivec3 cells = glm::max(volume.dims - 1, glm::ivec3(1));
  const bool stale = !valid_ || volume.data != data_ || volume.type != type_ || dataVersion != version_ || brickSize != size_ ||
    cells != cells_;
  if (rebuilt)
    *rebuilt = stale;
  if (stale)
  {
    const Status st = build(volume, brickSize);
    if (st != Status::Ok)
      return st;
    data_ = volume.data;
    type_ = volume.type;
    version_ = dataVersion;
  }
  if (kappaMin != kappaMin_ || kappaMax != kappaMax_)
    assignSteps(kappaMin, kappaMax);
  return Status::Ok;
}

void VolumeBricks::updateClearance(float iso)
{
  if (!valid_ || (clearanceValid_ && iso == clearanceIso_))
    return;
  clearanceValid_ = false;
  const size_t total = stats_.size();
  try
  {
    clearance_.resize(total);
  }
  catch (const std::bad_alloc&)
  {
    clearance_.clear();
    return;
  }
  for (size_t b = 0; b < total; ++b)
    clearance_[b] = containsIso(stats_[b].min, stats_[b].max, iso) ? 0 : kClearanceMax;
  // The chessboard distance transform in two raster passes (Rosenfeld and Pfaltz): each
  // brick takes one more than the least of its 13 neighbours already visited, forward,
  // then of the other 13, backward. With all 26 neighbours one step apart this is exact.
  const glm::ivec3 n = count_;
  auto index = [&](int x, int y, int z) { return size_t(x + int64_t(n.x) * (y + int64_t(n.y) * z)); };
  auto pass = [&](int dir) {
    const glm::ivec3 first = dir > 0 ? glm::ivec3(0) : n - 1;
    for (int z = first.z; z >= 0 && z < n.z; z += dir)
      for (int y = first.y; y >= 0 && y < n.y; y += dir)
        for (int x = first.x; x >= 0 && x < n.x; x += dir)
        {
          const size_t at = index(x, y, z);
          int best = clearance_[at];
          if (best == 0)
            continue;
          // The neighbours before (x, y, z) in this pass' order: the 9 of the previous
          // plane, the 3 of the previous row and the previous brick of this row.
          for (int dz = -1; dz <= 0; ++dz)
            for (int dy = -1; dy <= 1; ++dy)
              for (int dx = -1; dx <= 1; ++dx)
              {
                if (dz == 0 && (dy > 0 || (dy == 0 && dx >= 0)))
                  continue;
                const int qx = x + dir * dx, qy = y + dir * dy, qz = z + dir * dz;
                if (qx < 0 || qy < 0 || qz < 0 || qx >= n.x || qy >= n.y || qz >= n.z)
                  continue;
                const int c = clearance_[index(qx, qy, qz)] + 1;
                best = c < best ? c : best;
              }
          clearance_[at] = uint8_t(best);
        }
  };
  pass(1);
  pass(-1);
  clearanceIso_ = iso;
  clearanceValid_ = true;
}

void VolumeBricks::updateFrontShell(float iso)
{
  if (!valid_ || (shellValid_ && iso == shellIso_))
    return;
  shellValid_ = false;
  shell_.clear();
  shellBricks_.clear();
  const FrontBlocks f = frontBlocks();
  const glm::ivec3 n = f.count;
  auto mayHold = [&](glm::ivec3 b) {
    const BrickRange& r = f.ranges[f.indexOf(b)];
    return containsIso(r.min, r.max, iso);
  };
  try
  {
    for (int z = 0; z < n.z; ++z)
      for (int y = 0; y < n.y; ++y)
        for (int x = 0; x < n.x; ++x)
        {
          const glm::ivec3 b(x, y, z);
          if (!mayHold(b))
            continue;
          uint32_t faces = 0;
          for (int a = 0; a < 3; ++a)
            for (int side = 0; side < 2; ++side)
            {
              glm::ivec3 nb = b;
              nb[a] += side == 0 ? -1 : 1;
              if (nb[a] < 0 || nb[a] >= n[a] || !mayHold(nb))
                faces |= 1u << (2 * a + side);
            }
          if (faces != 0)
            shell_.push_back({ b, faces });
        }
    shell_.shrink_to_fit(); // grown by doubling; it is rebuilt only when the isovalue changes
    // Each brick's slot in shellBricks_, -1 before its first block.
    std::vector<int32_t> slot(stats_.size(), -1);
    const BrickGrid g = grid();
    for (const FrontShellBlock& e : shell_)
    {
      const glm::ivec3 lo = e.block * kFrontBlock, hi = glm::min(lo + kFrontBlock, cells_);
      int32_t& k = slot[size_t(g.indexOf(lo / size_))];
      if (k < 0)
      {
        k = int32_t(shellBricks_.size());
        shellBricks_.push_back({ lo, hi, e.faces });
        continue;
      }
      FrontShellBrick& u = shellBricks_[size_t(k)];
      u.lo = glm::min(u.lo, lo);
      u.hi = glm::max(u.hi, hi);
      u.faces |= e.faces;
    }
    shellBricks_.shrink_to_fit();
  }
  catch (const std::bad_alloc&)
  {
    shell_.clear();
    shell_.shrink_to_fit();
    shellBricks_.clear();
    shellBricks_.shrink_to_fit();
    return;
  }
  shellIso_ = iso;
  shellValid_ = true;
}

FrontBlocks VolumeBricks::frontBlocks() const
{
  FrontBlocks f;
  f.ranges = blocks_.data();
  f.count = blockCount_;
  f.cells = cells_;
  if (shellValid_)
  {
    f.shell = shell_.data();
    f.shellSize = shell_.size();
    f.shellBricks = shellBricks_.data();
    f.shellBrickCount = shellBricks_.size();
    f.shellIso = shellIso_;
    f.hasShell = true;
  }
  return f;
}

BrickGrid VolumeBricks::grid() const
{
  BrickGrid g;
  g.bricks = stats_.data();
  g.count = count_;
  g.size = size_;
  g.cells = cells_;
  g.regions = regions_.empty() ? nullptr : regions_.data();
  g.regionCount = regionCount_;
  if (clearanceValid_)
  {
    g.clearance = clearance_.data();
    g.clearanceIso = clearanceIso_;
  }
  return g;
}

} // namespace pbvr
