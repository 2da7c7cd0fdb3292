// core.Volume.SampleLanes*: the v3 copy's vector sampling, gradient and cell ranges agree
// with the scalar ones to the bit, so the two copies' frames differ only by fused
// multiply-adds (CpuKernels.h).
// This file is built for the baseline and runs the checks only where the processor can.
#include "SampleLanes.h"

#include <gtest/gtest.h>

namespace
{

bool canRun()
{
  return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
}

TEST(Volume, SampleLanesMatchScalarForEachType)
{
  if (!canRun())
    GTEST_SKIP() << "this processor has no AVX2 and FMA";
  for (int type = 0; type < 6; ++type)
  {
    const LanesCheck packed = sampleLanesAgainstScalar(type, true);
    EXPECT_EQ(packed.lanes, packed.points) << "type " << type; // every point took the vector path
    EXPECT_EQ(packed.mismatches, 0) << "type " << type << " of " << packed.points;
    EXPECT_EQ(packed.offReference, 0) << "type " << type;
    EXPECT_GT(packed.gradients, packed.points / 8) << "type " << type;
    EXPECT_EQ(packed.gradientLanes, packed.gradients) << "type " << type;
    EXPECT_EQ(packed.gradientMismatches, 0) << "type " << type << " of " << packed.gradients;
    EXPECT_GT(packed.cells, 0) << "type " << type;
    EXPECT_EQ(packed.rangeMismatches, 0) << "type " << type << " of " << packed.cells;
  }
}

TEST(Volume, SampleLanesLeaveStridedAndThinVolumesAgreeing)
{
  if (!canRun())
    GTEST_SKIP() << "this processor has no AVX2 and FMA";
  for (int type = 0; type < 6; ++type)
  {
    const LanesCheck strided = sampleLanesAgainstScalar(type, false);
    EXPECT_EQ(strided.lanes, 0) << "type " << type; // x not packed: one corner at a time
    EXPECT_EQ(strided.mismatches, 0) << "type " << type;
    EXPECT_EQ(strided.offReference, 0) << "type " << type;
    EXPECT_EQ(strided.gradientLanes, 0) << "type " << type;
    EXPECT_EQ(strided.gradientMismatches, 0) << "type " << type;
    EXPECT_EQ(strided.rangeMismatches, 0) << "type " << type;
  }
  const LanesCheck thin = sampleLanesOnThinVolume();
  EXPECT_EQ(thin.lanes, thin.points);
  EXPECT_EQ(thin.mismatches, 0);
  EXPECT_EQ(thin.offReference, 0);
  EXPECT_GT(thin.cells, 0);
  EXPECT_EQ(thin.rangeMismatches, 0);
}

// The neighbours' depths searched cell by cell (searchNeighbourDepths): the v3 copy chooses
// the neighbour in vector registers, the same one as the loop of the other copies.
TEST(Refresh, NeighbourLanesChooseTheLoopsNeighbour)
{
  if (!canRun())
    GTEST_SKIP() << "this processor has no AVX2 and FMA";
  const NeighbourCheck c = neighbourLanesAgainstLoop();
  EXPECT_GT(c.checked, 10000);
  EXPECT_GT(c.found, c.checked / 4);    // a neighbour is chosen often,
  EXPECT_GT(c.lineExcluded, c.checked / 50); // and the line test rules one out often
  EXPECT_EQ(c.mismatches, 0) << "of " << c.checked;
}

} // namespace
