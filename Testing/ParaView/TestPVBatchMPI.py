"""Two MPI ranks of pvbatch give the one-rank picture, piece seam included.

Renders headsq (iso 500) with `pvbatch` (1 rank) and `mpiexec -np 2 pvbatch`, each rank
drawing its piece and IceT compositing them, and asserts:
  * the two ranks drew different pieces whose own cells meet at a shared layer of points
    (no gap of a cell between them), each with 3 ghost layers of the other's cells;
  * the 2-rank images equal the 1-rank images within the bound of the regression tests
    (at most 1 % of the pixels off by more than 8 levels);
  * along the piece boundary, seen edge on (the image rows where the boundary plane
    projects, +-2 rows), at most 0.5 % of the pixels differ by more than 8 levels, and the
    largest difference there is no larger than elsewhere in the image plus 8 levels: the
    seam is not visible;
  * after 1-degree turns, interactive renders are predicted on every rank, and the
    composited predicted frame equals the one-rank predicted frame within the bound.

    python3 TestPVBatchMPI.py --pvbatch PVBATCH --mpiexec MPIEXEC PLUGIN_DIR DATA_DIR TEMP_DIR
"""
import argparse
import json
import os
import subprocess
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import numpy as np  # noqa: E402

import pbvr_pvtest as T  # noqa: E402

# With ghost layers each rank computes the seam's hits and normals from the same samples
# as one rank; only the rays' rounding in the piece's shifted index space differs, which
# can flip a grazing ray now and then. Measured (2 cores, Mesa): max difference 0 levels
# on the seam rows, 1 elsewhere. Without ghost layers (normals clamped at the piece face)
# 10 % of the seam pixels differed by more than 8 levels (max 45): this bound is 0.5 %.
SEAM_FRACTION = 0.005

here = os.path.dirname(os.path.abspath(__file__))
ap = argparse.ArgumentParser()
ap.add_argument("--pvbatch", default="pvbatch")
ap.add_argument("--mpiexec", default="mpiexec")
ap.add_argument("plugin_dir")
ap.add_argument("data_dir")
ap.add_argument("temp_dir")
args = ap.parse_args()
out = os.path.join(os.path.abspath(args.temp_dir), "paraview-mpi")
os.makedirs(out, exist_ok=True)
failures = []


def check(name, cond, detail=""):
    print("%s: %s %s" % ("ok" if cond else "FAIL", name, detail))
    if not cond:
        failures.append(name + " " + detail)


def run(cmd, label):
    print("running:", " ".join(cmd), flush=True)
    try:
        p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, timeout=150, text=True)
    except subprocess.TimeoutExpired:
        raise SystemExit("%s: timed out" % label)
    if p.returncode != 0:
        print(p.stdout)
        raise SystemExit("%s: exit status %d" % (label, p.returncode))


render = [os.path.join(here, "PVBatchMPIRender.py"), args.plugin_dir, args.data_dir]
run([args.pvbatch, "--symmetric"] + render + [os.path.join(out, "one")], "1 rank")
run([args.mpiexec, "--allow-run-as-root", "--oversubscribe", "-np", "2", args.pvbatch, "--symmetric"]
    + render + [os.path.join(out, "two")], "2 ranks")

ranks = [json.load(open(os.path.join(out, "two-rank%d.json" % r))) for r in (0, 1)]
e0, e1 = ranks[0]["owned"], ranks[1]["owned"]
g0, g1 = ranks[0]["extent"], ranks[1]["extent"]
whole = json.load(open(os.path.join(out, "one-rank0.json")))["extent"]
print("whole extent", whole, "rank 0 piece", e0, "with ghosts", g0, "rank 1 piece", e1, "with ghosts", g1)
split = [a for a in range(3) if (e0[2 * a], e0[2 * a + 1]) != (e1[2 * a], e1[2 * a + 1])]
check("the ranks drew different pieces", len(split) == 1, "(axes %s)" % split)
if len(split) == 1:
    a = split[0]
    (lo, glo), (hi, ghi) = sorted([(e0, g0), (e1, g1)], key=lambda p: p[0][2 * a])
    boundary = lo[2 * a + 1]
    # Without a shared layer of points the cell between the pieces would be drawn by neither.
    check("the pieces' own cells meet at a shared layer of points", hi[2 * a] == boundary,
          "(axis %d: %d..%d and %d..%d)" % (a, lo[2 * a], lo[2 * a + 1], hi[2 * a], hi[2 * a + 1]))
    check("the pieces cover the whole extent", lo[2 * a] == whole[2 * a] and hi[2 * a + 1] == whole[2 * a + 1])
    # The representation asks for 3 ghost levels (vtkPredictionBufferIsosurfaceRepresentation).
    check("each piece carries 3 ghost layers across the boundary",
          glo[2 * a + 1] == boundary + 3 and ghi[2 * a] == boundary - 3,
          "(%d..%d and %d..%d)" % (glo[2 * a], glo[2 * a + 1], ghi[2 * a], ghi[2 * a + 1]))

for view in ("side", "oblique"):
    one = T.read_png(os.path.join(out, "one-%s.png" % view))
    two = T.read_png(os.path.join(out, "two-%s.png" % view))
    diff = np.abs(one - two).max(axis=2)
    f = T.changed_fraction(one, two)
    fg = T.foreground_fraction(one, [round(255 * c) for c in (0.1, 0.1, 0.15)])
    check("%s: the surface is in the picture" % view, fg > 0.05, "(%.1f %%)" % (100 * fg))
    check("%s: 2 ranks = 1 rank" % view, f <= T.MAX_CHANGED_FRACTION,
          "(%.3f %% of pixels off by more than %d levels, max %d)" % (100 * f, T.MAX_LEVELS, diff.max()))
    if view != "side" or len(split) != 1 or split[0] != 2:
        continue
    # Edge on: the boundary plane k = boundary projects to (nearly) one display row.
    h = one.shape[0]
    ys = [c["display"][1] for c in ranks[0]["views"]["side"] if c["ijk"][2] == boundary]
    ys = ys or [c["display"][1] for c in ranks[1]["views"]["side"] if c["ijk"][2] == boundary]
    row = h - 1 - int(round(float(np.mean(ys))))  # image rows run top to bottom
    spread = max(ys) - min(ys)
    band = slice(max(row - 2, 0), min(row + 3, h))
    seam = diff[band, :]
    elsewhere = np.delete(diff, np.arange(band.start, band.stop), axis=0)
    covered = np.abs(one[band] - np.asarray([26, 26, 38])).max(axis=2) > 2
    sf = float(np.mean(seam > T.MAX_LEVELS))
    print("seam rows %d..%d (projected spread %.2f px): surface in %d of %d seam pixels, "
          "max difference %d there, %d elsewhere, %.3f %% above %d levels"
          % (band.start, band.stop - 1, spread, covered.sum(), covered.size, seam.max(),
             elsewhere.max(), 100 * sf, T.MAX_LEVELS))
    check("side: the boundary plane is seen edge on", spread < 1.0, "(%.2f px)" % spread)
    check("side: the surface crosses the seam rows", covered.mean() > 0.2, "(%.1f %%)" % (100 * covered.mean()))
    check("side: seam rows equal (1 rank vs 2)", sf <= SEAM_FRACTION, "(%.3f %%, bound %.1f %%)" % (100 * sf, 100 * SEAM_FRACTION))
    check("side: the seam differs no more than the rest of the image",
          seam.max() <= elsewhere.max() + T.MAX_LEVELS, "(%d vs %d)" % (seam.max(), elsewhere.max()))

# Interactive frames: every rank predicted from its own piece's buffer, and the composited
# predicted frame is the one-rank predicted frame within the regression bound.
for r in ranks:
    print("rank %d interactive frames: %s" % (r["rank"], r["interactive_kinds"]))
    check("rank %d: interactive renders after a turn are predicted" % r["rank"],
          r["interactive_kinds"] == ["predicted"] * 3, str(r["interactive_kinds"]))
one = T.read_png(os.path.join(out, "one-interactive.png"))
two = T.read_png(os.path.join(out, "two-interactive.png"))
f = T.changed_fraction(one, two)
check("interactive (predicted) frame: 2 ranks = 1 rank", f <= T.MAX_CHANGED_FRACTION,
      "(%.3f %% of pixels off by more than %d levels, max %d)" % (100 * f, T.MAX_LEVELS, np.abs(one - two).max()))

if failures:
    print("FAILED:\n  " + "\n  ".join(failures))
    sys.exit(1)
print("all checks passed")
