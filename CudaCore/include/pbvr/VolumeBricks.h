// Host side of variance bricking (paper 4.5): builds the per-brick statistics in one
// pass over the data and assigns each brick its step. Rebuilt only when the data or the
// brick size changes; a kappa change only reassigns steps.
#pragma once

#include "pbvr/Bricks.h"
#include "pbvr/Status.h"
#include "pbvr/Volume.h"

#include <vector>

namespace pbvr
{

class VolumeBricks
{
public:
  /// Brings the bricks up to date for this volume (identified by dataVersion) and these
  /// settings. Returns true in `rebuilt` when the statistics were recomputed.
  Status update(const VolumeDesc& volume, uint64_t dataVersion, int brickSize, float kappaMin, float kappaMax,
    bool* rebuilt = nullptr);

  /// Statistics of every brick from scratch (parallel over bricks).
  Status build(const VolumeDesc& volume, int brickSize);
  /// dt of every brick from its variance and the kappa range (Eq. 2, PAPER.md note 1).
  void assignSteps(float kappaMin, float kappaMax);

  /// The clearance map (BrickGrid::clearance) for `iso`, rebuilt where the isovalue or
  /// the statistics changed since the last call: two passes over the bricks. Without
  /// memory for it the grid has none and the walks use the regions alone.
  void updateClearance(float iso);

  /// FrontBlocks::shell and shellBricks for `iso`, rebuilt where the isovalue or the
  /// statistics changed since the last call: one pass over the blocks, then one over the
  /// shell. Without memory for them there is none.
  void updateFrontShell(float iso);

  BrickGrid grid() const;
  /// The ranges of the blocks of kFrontBlock^3 cells (built with the bricks), and their
  /// shell where updateFrontShell made one.
  FrontBlocks frontBlocks() const;
  /// Variances are in the data's units squared, times one power of two where the
  /// largest would not fit a float (data beyond ~1e19): only their ratios matter to kappa.
  const std::vector<BrickStatistics>& statistics() const { return stats_; }
  /// The range of each region of kRegionBricks^3 bricks (BrickGrid::regions), x fastest.
  const std::vector<BrickRange>& regions() const { return regions_; }
  float varianceMin() const { return vMin_; }
  float varianceMax() const { return vMax_; }
  int brickSize() const { return size_; }
  const std::vector<uint8_t>& clearance() const { return clearance_; }
  size_t bytes() const
  {
    return stats_.size() * sizeof(BrickStatistics) + (regions_.size() + blocks_.size()) * sizeof(BrickRange) +
      clearance_.size() + shell_.capacity() * sizeof(FrontShellBlock) +
      shellBricks_.capacity() * sizeof(FrontShellBrick);
  }
  void clear();

private:
  void buildRegions();

  std::vector<BrickStatistics> stats_;
  std::vector<BrickRange> regions_;
  std::vector<BrickRange> blocks_; ///< frontBlocks()
  std::vector<uint8_t> clearance_;
  float clearanceIso_ = 0.0f;
  bool clearanceValid_ = false;
  std::vector<FrontShellBlock> shell_; ///< frontBlocks().shell
  std::vector<FrontShellBrick> shellBricks_; ///< frontBlocks().shellBricks
  float shellIso_ = 0.0f;
  bool shellValid_ = false;
  glm::ivec3 count_{ 0 }, cells_{ 0 }, regionCount_{ 0 }, blockCount_{ 0 };
  int size_ = 0;
  float vMin_ = 0.0f, vMax_ = 0.0f, kappaMin_ = -1.0f, kappaMax_ = -1.0f;
  uint64_t version_ = 0;
  const void* data_ = nullptr;
  ScalarType type_ = ScalarType::Float32;
  bool valid_ = false;
};

} // namespace pbvr
