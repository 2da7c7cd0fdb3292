// Seeded randomized property test of the core (FuzzCase.h): each iteration feeds 512
// bytes from mt19937(seed + iteration) to the fuzz case and expects every invariant to
// hold. CI runs 1000 iterations from seed 1; a longer run:
//   PBVR_FUZZ_ITERATIONS=100000 PBVR_FUZZ_SEED=7 build/bin/pbvrCoreTests --gtest_filter='Fuzz.*'
// A failure prints the iteration's seed; rerun it alone with PBVR_FUZZ_SEED=<seed>
// PBVR_FUZZ_ITERATIONS=1. The same cases run under libFuzzer with FuzzTarget.cpp.
#include "FuzzCase.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>

namespace
{

uint64_t envOr(const char* name, uint64_t fallback)
{
  const char* v = std::getenv(name);
  return v && *v ? std::strtoull(v, nullptr, 10) : fallback;
}

} // namespace

TEST(Fuzz, RandomVolumesCamerasAndSettingsKeepEveryInvariant)
{
  const uint64_t iterations = envOr("PBVR_FUZZ_ITERATIONS", 1000);
  const uint64_t seed = envOr("PBVR_FUZZ_SEED", 1);
  int failures = 0;
  pbvr::fuzz::Coverage cov;
  for (uint64_t it = 0; it < iterations && failures < 5; ++it)
  {
    std::mt19937 rng(uint32_t(seed + it));
    uint8_t bytes[512];
    for (uint8_t& b : bytes)
      b = uint8_t(rng() >> 24);
    const std::string failure = pbvr::fuzz::runCase(bytes, sizeof(bytes), &cov);
    if (!failure.empty())
    {
      ++failures;
      ADD_FAILURE() << "PBVR_FUZZ_SEED=" << seed + it << " PBVR_FUZZ_ITERATIONS=1: " << failure;
    }
  }
  std::printf("fuzz: %llu iterations from seed %llu, %d failures; %llu frames (%llu predicted), %llu pixels, %llu "
              "hits, %llu volumes with NaN/Inf\n",
    (unsigned long long)iterations, (unsigned long long)seed, failures, (unsigned long long)cov.frames,
    (unsigned long long)cov.predicted, (unsigned long long)cov.pixels, (unsigned long long)cov.hits,
    (unsigned long long)cov.nonFinite);
  EXPECT_GT(cov.predicted, iterations / 4) << "the cases should reach predicted frames";
  EXPECT_GT(cov.hits, iterations) << "the cases should reach hits";
}
