// libFuzzer entry point for the core: the same cases and invariants as FuzzTest.cpp
// (FuzzCase.h), driven by coverage instead of a seed. Not part of the GCC build; with
// clang (Debian's clang-14 has libFuzzer), from the repository root:
//   clang++ -std=c++17 -O1 -g -fsanitize=fuzzer,address,undefined -ICudaCore/include \
//     -ITesting/Core Testing/Core/FuzzTarget.cpp CudaCore/src/CpuRenderer.cpp \
//     CudaCore/src/PredictionBuffer.cpp CudaCore/src/VolumeBricks.cpp -ltbb -o pbvr-fuzz
//   ./pbvr-fuzz -max_len=512 -max_total_time=600 corpus/
#include "FuzzCase.h"

#include <cstdio>
#include <cstdlib>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size)
{
  const std::string failure = pbvr::fuzz::runCase(data, size);
  if (!failure.empty())
  {
    std::fprintf(stderr, "pbvr fuzz invariant failed: %s\n", failure.c_str());
    std::abort();
  }
  return 0;
}
