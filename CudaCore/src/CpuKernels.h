// The CPU backend's hot code (the tile loop around renderPixel, the brick fronts and the
// sample-cost probe), compiled twice where the build allows: for the compiler's baseline, in
// pbvr_cpu, and for x86-64-v3 (AVX2, BMI2, ...), in the library pbvr_cpu_v3, which
// exports nothing but its table. CpuRenderer picks a table at run time (CpuCode).
//
// Both copies are built from the same sources. The v3 copy contracts a * b + c into fused
// multiply-adds (one rounding instead of two), so its frames differ from the baseline's in
// the last bits, as the CUDA backend's do; the CpuCode tests hold the two copies to the
// limits of CPU against CUDA (BackendAgreement.h). It also reads a cell's corners into
// vector registers (VolumeView::sampleLanes, gradientLanes, cellCorners) and chooses a
// pixel's neighbour in them (nearestNearerNeighbourLanes), which changes no bit of its own
// frames (core.Volume.SampleLanes*, core.Refresh.NeighbourLanesChooseTheLoopsNeighbour).
#pragma once

#include "pbvr/Frame.h"
#include "pbvr/Renderer.h"

namespace pbvr
{

/// The work of a set of tiles, summed per thread and then per frame.
struct Totals
{
  uint64_t pixels[int(TraversalKind::Count)] = {};
  uint64_t hits = 0, samples = 0, cells = 0, bricksSkipped = 0;

  /// One ray's work, shown in `area` pixels.
  void add(const PixelResult& px, uint64_t area)
  {
    pixels[int(px.kind)] += area;
    hits += px.hit ? area : 0;
    samples += px.counters.samples;
    cells += px.counters.cells;
    bricksSkipped += px.counters.bricksSkipped;
  }
  /// Adds these sums into `into`: another tile's totals, or the frame's FrameStatistics
  /// (which has the same fields).
  template <class S>
  void addTo(S& into) const
  {
    for (int k = 0; k < int(TraversalKind::Count); ++k)
      into.pixels[k] += pixels[k];
    into.hits += hits;
    into.samples += samples;
    into.cells += cells;
    into.bricksSkipped += bricksSkipped;
  }
};

/// One frame's tiles: the image is cut into tilesX columns of `tile` × `tile` pixels.
struct TileJob
{
  const VolumeDesc* volume = nullptr;
  BrickGrid grid;
  const FrameParams* params = nullptr;
  FrameBuffers out;
  int tile = 16, tilesX = 1;
};

/// The entry points of one compiled copy.
struct CpuKernels
{
  CpuCode code; ///< what this copy was compiled for
  /// Renders tiles [begin, end) of the job, adding their work to `totals`.
  void (*renderTiles)(const TileJob& job, int begin, int end, Totals& totals);
  /// sampleCostNs, as this copy's code samples.
  double (*sampleCostNs)(const VolumeDesc& desc, int hits);
  /// brickFrontsOf, in this copy's code: it projects every block of the front shell.
  bool (*brickFronts)(const FrameParams& p, const FrontBlocks& blocks, std::vector<FrontRect>& rects,
    std::vector<uint32_t>& bands, float* front, float* back);
};

} // namespace pbvr

extern "C"
{
  extern const pbvr::CpuKernels pbvrCpuKernelsBaseline;
#if defined(PBVR_HAVE_CPU_V3)
  extern const pbvr::CpuKernels pbvrCpuKernelsV3;
#endif
}
