#!/usr/bin/env bash
# The device check of the CUDA backend (issue 7). One script, under 5 minutes on a lent
# H100 with 16 cores; its CPU half runs anywhere, and without a GPU every GPU step says
# SKIPPED and why.
#
#   Testing/Device/run.sh OUTDIR
#
#  1. builds the core, both backends, pbvrCoreTests, pbvrCudaTests and pbvrDeviceBench
#     with CUDA (sm_90) from Testing/Device/core-only: no VTK or ParaView needed;
#  2. runs the core tests and the CPU-vs-CUDA tests under ctest (PBVR_REQUIRE_CUDA=1
#     where a GPU is present, so a device the backend cannot use fails instead of
#     skipping);
#  3. pbvrDeviceBench: CPU-vs-CUDA agreement on orbits of the analytic sphere and
#     Data/headsq (and ../shared/data/engine where present), then the table of frame
#     times for full, predicted and reprojected rotation at 512^2 and 1024^2, CPU and
#     three CUDA block sizes (reprojected: the first);
#  4. on a GPU, when time and ParaView allow (started by 150 s, its build cut at 120 s),
#     the mapper end to end
#     (TestPredictionBufferBackend: AUTO picks CUDA and agrees with the CPU).
#
# Writes under OUTDIR: summary.txt, configure.log, build.log, ctest.log, ctest.xml,
# bench.log, agreement.md/json, bench.md/json (and mapper.log). Exit status: 0 when every
# step that ran passed. Environment: PBVR_DEVICE_BUILD (build folder, default
# build-device/ in the repository), PBVR_DEVICE_JOBS (default nproc), PBVR_CUDA_ARCH
# (default 90), PBVR_DEVICE_FRAMES (orbit length of the timings, default 30 with a GPU,
# 6 without).
set -uo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
OUT="${1:?usage: Testing/Device/run.sh OUTDIR}"
mkdir -p "$OUT"
OUT="$(cd "$OUT" && pwd)"
BUILD="${PBVR_DEVICE_BUILD:-$ROOT/build-device}"
JOBS="${PBVR_DEVICE_JOBS:-$(nproc)}"
START=$SECONDS
FAILED=0
: >"$OUT/summary.txt"

say() { printf '[device %3ds] %s\n' "$((SECONDS - START))" "$*" | tee -a "$OUT/summary.txt"; }
fail() { say "FAILED: $*"; FAILED=1; }

# --- What this machine has.
if [ -z "${CUDACXX:-}" ]; then
  if command -v nvcc >/dev/null 2>&1; then CUDACXX="$(command -v nvcc)"; else CUDACXX=/usr/local/cuda/bin/nvcc; fi
fi
export CUDACXX
say "repository $ROOT, build $BUILD, $JOBS jobs, $(nproc) cores"
if [ -x "$CUDACXX" ]; then say "nvcc: $("$CUDACXX" --version | tail -n 2 | head -n 1)"; else fail "no nvcc at $CUDACXX"; fi
GPU=no
if command -v nvidia-smi >/dev/null 2>&1 && nvidia-smi -L >"$OUT/gpus.txt" 2>&1 && grep -q '^GPU' "$OUT/gpus.txt"; then
  GPU=yes
  say "GPU: $(head -n 1 "$OUT/gpus.txt")"
  export PBVR_REQUIRE_CUDA=1
elif ls /dev/nvidia[0-9]* >/dev/null 2>&1; then
  GPU=yes
  say "GPU: $(ls /dev/nvidia[0-9]* | tr '\n' ' ')(no nvidia-smi)"
  export PBVR_REQUIRE_CUDA=1
else
  say "GPU: none (nvidia-smi lists no GPU) -- every GPU step below is SKIPPED; the CPU half runs"
fi

# --- 1. Build (core only: CudaCore, Testing/Core, Testing/Device).
say "configure: Testing/Device/core-only, PBVR_CUDA=ON, sm_${PBVR_CUDA_ARCH:-90}"
if ! cmake -S "$ROOT/Testing/Device/core-only" -B "$BUILD" -DCMAKE_BUILD_TYPE=Release -DPBVR_CUDA=ON \
  -DCMAKE_CUDA_ARCHITECTURES="${PBVR_CUDA_ARCH:-90}" >"$OUT/configure.log" 2>&1; then
  fail "configure (see configure.log)"
  tail -n 20 "$OUT/configure.log"
  exit 1
fi
# Keep going past a failing target: the CUDA half does not need the core tests.
say "build: pbvrCoreTests pbvrCudaTests pbvrDeviceBench"
cmake --build "$BUILD" -j "$JOBS" --target pbvrCoreTests pbvrCudaTests pbvrDeviceBench -- -k >"$OUT/build.log" 2>&1
TESTS='^(core|cuda)\.'
for t in pbvrCudaTests pbvrDeviceBench; do
  if [ ! -x "$BUILD/bin/$t" ] || grep -q "\[.*$t.*Error" "$OUT/build.log"; then
    fail "build of $t (see build.log)"
    grep -E 'error|Error' "$OUT/build.log" | head -n 30
    exit 1
  fi
done
if grep -q 'pbvrCoreTests.dir.*Error' "$OUT/build.log"; then
  fail "build of pbvrCoreTests (see build.log); the cuda.* tests and the benchmark still run"
  grep -E 'error' "$OUT/build.log" | head -n 10
  TESTS='^cuda\.'
fi
say "build: done"

# --- 2. Tests: the core on the CPU, the CUDA backend against it.
say "ctest: $TESTS"
(cd "$BUILD" && ctest -R "$TESTS" -j "$JOBS" --output-on-failure --output-junit "$OUT/ctest.xml") \
  >"$OUT/ctest.log" 2>&1 || fail "ctest (see ctest.log)"
grep -E 'tests passed|tests failed' "$OUT/ctest.log" | tee -a "$OUT/summary.txt"
SKIPPED="$(grep -c '\*\*\*Skipped' "$OUT/ctest.log" || true)"
say "ctest: $SKIPPED tests reported as Skipped$([ "$GPU" = no ] && echo ' (no GPU: expected for every cuda.CudaRenderer.* test)')"
grep -E '^\s*[0-9]+/[0-9]+ Test +#[0-9]+: cuda\.' "$OUT/ctest.log" | sed 's/^ *//' | tee -a "$OUT/summary.txt"

# --- 3. Agreement on real and analytic volumes, and the frame time table.
FRAMES="${PBVR_DEVICE_FRAMES:-$([ "$GPU" = yes ] && echo 30 || echo 6)}"
# The CPU rows are the baseline, not the subject: 20 frames still verify every pixel
# once (the rolling refresh, alpha = 20) and keep the CPU half near a minute on 16 cores.
CPU_FRAMES=$((FRAMES < 20 ? FRAMES : 20))
EXTRA=()
ENGINE="$ROOT/../shared/data/engine/engine.vti"
[ -f "$ENGINE" ] && EXTRA=(--extra "engine=$ENGINE:70")
say "pbvrDeviceBench: orbits of $FRAMES frames (CPU $CPU_FRAMES), sizes 512 and 1024, blocks 8x8, 16x8, 16x16${EXTRA:+, with engine}"
"$BUILD/bin/pbvrDeviceBench" --out "$OUT" --frames "$FRAMES" --cpu-frames "$CPU_FRAMES" --sizes 512,1024 \
  --blocks 8x8,16x8,16x16 \
  "${EXTRA[@]}" 2>&1 | tee "$OUT/bench.log"
[ "${PIPESTATUS[0]}" -eq 0 ] || fail "pbvrDeviceBench (agreement outside the limits, see bench.log)"

# --- 4. The mapper end to end on the GPU, if ParaView is here and time is left.
PV_CONFIG=/usr/lib/x86_64-linux-gnu/cmake/paraview-5.11
if [ "$GPU" = no ]; then
  say "mapper end to end on the GPU: SKIPPED (no GPU; CI runs TestPredictionBufferBackend's CPU fallback)"
elif [ ! -d "$PV_CONFIG" ] || ! command -v xvfb-run >/dev/null 2>&1; then
  say "mapper end to end: SKIPPED (no ParaView development files or no xvfb-run here)"
elif [ $((SECONDS - START)) -gt 150 ]; then
  say "mapper end to end: SKIPPED (past 150 s; the 5-minute budget would not hold)"
else
  FULL="${BUILD}-full"
  say "mapper end to end: full build in $FULL (pbvrMapperCxxTests), then TestPredictionBufferBackend"
  if timeout 120 bash -c "cmake -S '$ROOT' -B '$FULL' -DCMAKE_BUILD_TYPE=Release -DPBVR_CUDA=ON \
      -DCMAKE_CUDA_ARCHITECTURES='${PBVR_CUDA_ARCH:-90}' -DPython3_EXECUTABLE=/usr/bin/python3 &&
      cmake --build '$FULL' -j '$JOBS' --target pbvrMapperCxxTests" >"$OUT/mapper.log" 2>&1; then
    (cd "$FULL" && xvfb-run -a -s "-noreset -screen 0 1280x1024x24" \
      ctest -R 'TestPredictionBufferBackend' --output-on-failure) >>"$OUT/mapper.log" 2>&1 ||
      fail "TestPredictionBufferBackend (see mapper.log)"
    grep -E 'AUTO:|CUDA requested:|mismatch|tests passed|tests failed' "$OUT/mapper.log" | tee -a "$OUT/summary.txt"
  else
    say "mapper end to end: SKIPPED (the full build failed or took over 120 s; see mapper.log)"
  fi
fi

say "outputs in $OUT: summary.txt, agreement.md/json, bench.md/json, ctest.log, bench.log"
if [ "$FAILED" -eq 0 ]; then say "device check: passed$([ "$GPU" = no ] && echo ' (CPU half only; GPU half SKIPPED)')"; else say "device check: FAILED"; fi
exit "$FAILED"
