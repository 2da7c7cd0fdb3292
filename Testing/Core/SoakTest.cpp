// Soak: 10 000 frames of rotation of one view, with the isovalue changed at random every
// few dozen frames (each change invalidates the prediction), on a 24^3 volume in a 48^2
// image. Memory must stay flat: the resident set after 500 frames of warm-up and after
// the last frame are printed, and their difference must stay under 2 MiB.
#include "FrameChecks.h"
#include "TestFields.h"

#include <gtest/gtest.h>

#include <unistd.h>

#include <cstdio>
#include <random>

using namespace pbvr;

namespace
{

/// Resident set size of this process in bytes (/proc/self/statm), or 0.
long long residentBytes()
{
  long long pages = 0, resident = 0;
  if (FILE* f = std::fopen("/proc/self/statm", "r"))
  {
    if (std::fscanf(f, "%lld %lld", &pages, &resident) != 2)
      resident = 0;
    std::fclose(f);
  }
  return resident * sysconf(_SC_PAGESIZE);
}

} // namespace

TEST(Soak, TenThousandFramesOfRotationWithIsovalueChangesKeepMemoryFlat)
{
  const glm::ivec3 dims(24);
  const glm::dvec3 centre(11.5);
  const std::vector<float> data = test::sampleGrid<float>(dims, test::SphereField{ centre });
  const VolumeDesc vol = test::describe(data, dims);
  std::mt19937 rng(6);
  std::uniform_real_distribution<double> isoDist(3.0, 11.0);
  CpuRenderer cpu;
  VolumeBricks bricks;
  View view;
  double iso = 8.0;
  long long warm = 0;
  uint64_t hits = 0, predicted = 0, invalidated = 0;
  for (int f = 0; f < 10000; ++f)
  {
    if (rng() % 40 == 0)
      iso = isoDist(rng);
    const FrameRequest r = test::lookAtRequest(vol, test::orbitEye(centre, 90.0, 0.7 * f), centre, 48, 48, iso);
    FrameStatistics st;
    ASSERT_EQ(cpu.render(r, bricks, view, st), Status::Ok) << "frame " << f;
    hits += st.hits;
    predicted += st.kind == FrameKind::Predicted;
    invalidated += st.invalidation == InvalidationReason::Isovalue;
    if (f == 499)
      warm = residentBytes();
  }
  const long long end = residentBytes();
  std::printf("soak: 10000 frames (%llu predicted, %llu isovalue changes), RSS after warm-up %.2f MiB, at the end "
              "%.2f MiB, growth %.3f MiB\n",
    (unsigned long long)predicted, (unsigned long long)invalidated, warm / 1048576.0, end / 1048576.0,
    (end - warm) / 1048576.0);
  ASSERT_GT(warm, 0) << "no /proc/self/statm";
  EXPECT_GT(predicted, 5000u);
  EXPECT_GT(invalidated, 100u);
  EXPECT_GT(hits, 10000u * 50u);
  EXPECT_LT(end - warm, 2LL << 20);
}
