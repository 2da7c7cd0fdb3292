// The x86-64-v3 sampling, gradient and cell ranges (VolumeView::sampleLanes, gradientLanes,
// cellCorners) checked against sampleScalar, gradientScalar and the voxels themselves, in
// SampleLanesV3.cpp, which is compiled for x86-64-v3.
#pragma once

#include <cstdint>

struct LanesCheck
{
  int64_t points = 0, lanes = 0, mismatches = 0;
  /// Samples farther than 1e-5 of the type's range from a weighted sum in double.
  int64_t offReference = 0;
  /// Points where a gradient's samples all lie inside the volume; of them, in lanes.
  int64_t gradients = 0, gradientLanes = 0, gradientMismatches = 0;
  /// Cells whose corners and range (cellCorners with lo and hi) differ from the 8 voxels
  /// read one by one, of `cells`.
  int64_t cells = 0, rangeMismatches = 0;
};

/// Scalar type 0..5: int8, uint8, int16, uint16, int32, float; `packed` false puts each
/// value at every other element (a component of a 2-component array).
LanesCheck sampleLanesAgainstScalar(int type, bool packed);
LanesCheck sampleLanesOnThinVolume();

/// searchNeighbourDepths' choice among a pixel's 8 neighbours (nearestNearerNeighbourLanes)
/// against the loop's (nearestNearerNeighbour), on random screens, at every pixel off the
/// edges: `checked` pixels, `found` with a neighbour chosen, `lineExcluded` where the line
/// test ruled out a nearer hit, `mismatches` whose results differ in any bit.
struct NeighbourCheck
{
  int64_t checked = 0, found = 0, lineExcluded = 0, mismatches = 0;
};
NeighbourCheck neighbourLanesAgainstLoop();
