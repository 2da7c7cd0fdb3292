"""./pbvr bench on small inputs: the JSON has every field the report reads, and the
figures in it are consistent with what each mode is (full equals itself, sparse-only does
no full traversal, the peers draw the same surface, full traversal of an analytic sphere
lies within the interpolation error of the exact surface).

    TestPythonBench.py ROOT TEMPDIR
"""
import json
import os
import sys

root, temp = sys.argv[1], sys.argv[2]
sys.path.insert(0, os.path.join(root, "Tools"))
import bench  # noqa: E402

failures = []


def check(ok, what):
    print(("ok    " if ok else "FAIL  ") + what)
    if not ok:
        failures.append(what)


REQUIRED = ("mean_ms", "p95_ms", "max_ms", "samples_per_pixel", "mismatch_pct", "depth_rmse_vox",
            "depth_p99_vox", "depth_max_vox", "psnr_db", "ssim", "peak_rss_mb", "buffer_bytes",
            "iso_change_ms", "wall_mean_ms", "frame_ms")

out = os.path.join(temp, "bench_bucky.json")
size, frames = 96, 8
bench.main([os.path.join(root, "Data", "bucky", "bucky.vti"), "--iso", "80", "--size", str(size),
            "--frames", str(frames), "--json", out, "--variant", "coarse:KappaMin=0.05,KappaMax=0.1",
            "--plots", os.path.join(temp, "bench_plots")])
with open(out) as f:
    r = json.load(f)
modes = r["modes"]
check(set(modes) == {"full", "predict", "predict-paper", "predict-uncertified", "predict-fine", "sparse-only",
                     "vtk-gpu-iso", "flying-edges", "coarse"},
      f"every default mode and the variant ran: {sorted(modes)}")
for name, m in modes.items():
    missing = [k for k in REQUIRED if k not in m]
    check(not missing, f"{name}: has every field (missing {missing})")
    check(len(m["frame_ms"]) == frames and all(t > 0 for t in m["frame_ms"]), f"{name}: {frames} positive frame times")
    check(m["p95_ms"] <= m["max_ms"] + 1e-9, f"{name}: p95 {m['p95_ms']:.2f} <= max {m['max_ms']:.2f}")
check(abs(r["speedup_predict_vs_full"] - modes["full"]["mean_ms"] / modes["predict"]["mean_ms"]) < 1e-9,
      "speedup_predict_vs_full is the ratio of the two mean_ms")
check(r["settings"]["coarse"] == {"KappaMin": 0.05, "KappaMax": 0.1}, "the variant's settings are recorded")

full = modes["full"]
check(full["mismatch_pct"] == 0 and full["depth_max_vox"] == 0 and full["ssim"] == 1.0 and full["psnr_db"] is None,
      "full against itself: no mismatch, no depth error, SSIM 1, PSNR undefined (identical)")
check(full["pixels_by_kind"]["sparse"] == 0 and full["pixels_by_kind"]["local"] == 0 and full["pixels_by_kind"]["full"] > 0,
      f"full traverses fully only: {full['pixels_by_kind']}")
check(abs(sum(full["pixels_by_kind"].values()) - size * size) < 1e-6, "pixel kinds sum to the image")
sparse = modes["sparse-only"]
check(sparse["pixels_by_kind"]["full"] == 0 and sparse["pixels_by_kind"]["sparse"] == full["pixels_by_kind"]["full"],
      f"sparse-only: sparse traversal on every ray that enters the box: {sparse['pixels_by_kind']}")
pred = modes["predict"]
check(pred["frame_kinds"].get("predicted", 0) >= frames - 3, f"predict predicts most frames: {pred['frame_kinds']}")
check(pred["pixels_by_kind"]["local"] > 0, "predict uses local traversal")
check(pred["mismatch_pct"] < 3.0, f"predict mismatch {pred['mismatch_pct']:.3f} % < 3 %")
check(0.5 < pred["ssim"] < 1.0, f"predict SSIM {pred['ssim']:.4f} in (0.5, 1)")
check(pred["iso_change_frame_kind"] == "sparse (isovalue preview)" and pred["iso_settled_frame_kind"].startswith("full"),
      f"an interactive isovalue change is a sparse preview, then a full frame: {pred['iso_change_frame_kind']}, "
      f"{pred['iso_settled_frame_kind']}")
walls = sorted(pred["iso_change_walls_ms"])
check(r["iso_changes"] == 5 and len(walls) == 5 and abs(pred["iso_change_wall_ms"] - walls[2]) < 1e-3,
      f"the isovalue change's latency is the median of {r['iso_changes']} changes: {walls}")
# At 96² a preview takes milliseconds, far inside the 200 ms of 5 frames a second: the
# fitted distance is a ray per pixel, and the preview sparse-only's frame (below).
check(r["interactive_rate"] == 5.0 and pred["iso_change_sample_distances"] == [1] * 5,
      f"at {r['interactive_rate']} frames a second every preview traces each pixel: "
      f"{pred['iso_change_sample_distances']}")
check(full["iso_change_frame_kind"].startswith("full") and full["iso_change_mismatch_pct"] == 0,
      f"full's isovalue change stays full (the reference): {full['iso_change_frame_kind']}")
check(0 <= pred["iso_change_mismatch_pct"] < 3.0 and pred["iso_change_depth_p99_vox"] >= 0
      and abs(pred["iso_change_mismatch_pct"] - sparse["iso_change_mismatch_pct"]) < 1e-9,
      f"the preview is measured against full's frame, and is sparse-only's: mismatch "
      f"{pred['iso_change_mismatch_pct']:.3f} % (sparse-only {sparse['iso_change_mismatch_pct']:.3f} %)")
check(pred["buffer_bytes"] >= 2 * 4 * size * size, f"predict's buffers hold at least two float prediction images: {pred['buffer_bytes']}")
paper = modes["predict-paper"]
check(paper["frame_kinds"].get("full (periodic refresh)", 0) == 0 and paper["pixels_by_kind"]["kept_miss"] == 0,
      f"predict-paper: no periodic frame within {frames} frames of alpha 10, no kept misses: {paper['frame_kinds']}")
check(pred["pixels_by_kind"]["kept_miss"] > 0, f"predict keeps misses: {pred['pixels_by_kind']}")
check(r["sample_ns"] > 0 and all(m["limit_ratio"] > 0 for m in modes.values() if "limit_ratio" in m)
      and "limit_ratio" in pred and "limit_ratio" not in modes["flying-edges"],
      f"one sample costs {r['sample_ns']:.1f} ns; every pbvr mode has a limit_ratio (predict {pred['limit_ratio']:.2f})")
names = [t["target"] for t in r["targets"]]
check(len(names) == 10 and all(isinstance(t["met"], bool) for t in r["targets"]),
      f"the 9 targets of the issue, and the isovalue change's full frame, are evaluated: {names}")
# A frame-time target's limit_ratio_needed: at that limit_ratio (its time outside the
# mapper unchanged) predict's figure for the target would be the limit itself, and the
# target is met exactly when predict's limit_ratio is at most it.
floor_ms, outside_ms = pred["mean_ms"] / pred["limit_ratio"], pred["wall_mean_ms"] - pred["mean_ms"]
fe_wall = modes["flying-edges"]["wall_mean_ms"]
figure_at = {
    "predict / flying-edges frame time (wall)": lambda k: (k * floor_ms + outside_ms) / fe_wall,
    "predict / vtk-gpu-iso frame time (wall)": lambda k: (k * floor_ms + outside_ms) / modes["vtk-gpu-iso"]["wall_mean_ms"],
    "full / predict frame time": lambda k: modes["full"]["mean_ms"] / (k * floor_ms)}
needs = {t["target"]: t for t in r["targets"] if "limit_ratio_needed" in t}
check(set(needs) == set(figure_at)
      and all(abs(figure_at[n](t["limit_ratio_needed"]) / t["limit"] - 1) < 1e-9 for n, t in needs.items())
      and all(t["met"] == (pred["limit_ratio"] <= t["limit_ratio_needed"] * (1 + 1e-12)) for t in needs.values()),
      "predict / flying edges, / the GPU mapper and full / predict each say the limit_ratio that would meet them: "
      + ", ".join(f"{t['limit_ratio_needed']:.2f} ({'met' if t['met'] else 'missed'})" for t in needs.values()))
spikes = next(t for t in r["targets"] if t["target"].startswith("predict p95"))
check(abs(spikes["value"] - pred["p95_ms"] / pred["mean_ms"]) < 1e-12, "the spike target is p95 / mean of predict")
fe = modes["flying-edges"]
check(fe["extract_ms"] > 0 and fe["triangles"] > 1000, f"flying edges extracted {fe['triangles']} triangles")
check(fe["mismatch_pct"] < 1.0 and fe["depth_p99_vox"] < 1.0,
      f"flying edges draws the surface full traversal finds: mismatch {fe['mismatch_pct']:.3f} %, p99 {fe['depth_p99_vox']:.3f} vox")
gpu = modes["vtk-gpu-iso"]
check(gpu["mismatch_pct"] < 5.0 and gpu["depth_p99_vox"] < 20.0,
      f"VTK's GPU isosurface is the same surface: mismatch {gpu['mismatch_pct']:.3f} %, p99 {gpu['depth_p99_vox']:.3f} vox")
check(os.path.getsize(os.path.join(temp, "bench_plots", "frame_times.png")) > 1000, "the frame-time plot was written")

# An analytic field, measured against its exact surface.
out = os.path.join(temp, "bench_sphere.json")
bench.main(["analytic:sphere:48", "--size", "96", "--frames", "6", "--exact-every", "5", "--modes", "full,predict",
            "--json", out, "--quiet"])
with open(out) as f:
    s = json.load(f)["modes"]
# Trilinear interpolation of |x| on a grid of h = 2/47 moves the sphere by up to about
# h^2 / (4 R) ~ 8e-4 in world units = 0.02 voxel along the normal; the bench measures
# along the ray, which stretches that by 1/cos of the incidence angle at the silhouette.
check(s["full"]["exact_depth_rmse_vox"] < 0.05, f"full vs the exact sphere: RMSE {s['full']['exact_depth_rmse_vox']:.4f} vox < 0.05")
check(s["full"]["exact_mismatch_pct"] < 0.5, f"full vs the exact sphere: mismatch {s['full']['exact_mismatch_pct']:.3f} % < 0.5 %")
check(s["predict"]["exact_depth_rmse_vox"] < 0.05, f"predict vs the exact sphere: RMSE {s['predict']['exact_depth_rmse_vox']:.4f} vox")

# Bad input: a clear message, no traceback.
for argv, expect in ((["/nonexistent.vti", "--iso", "1"], "no such file"),
                     ([os.path.join(root, "Data", "bucky", "bucky.vti"), "--iso", "80", "--modes", "bogus"], "unknown mode"),
                     ([os.path.join(root, "Data", "bucky", "bucky.vti"), "--iso", "80", "--array", "nope"], "no point array"),
                     ([os.path.join(root, "Data", "bucky", "bucky.vti"), "--iso", "80", "--variant", "x:Bogus=1"], "no setting 'Bogus'"),
                     ([os.path.join(root, "Data", "bucky", "bucky.vti"), "--iso", "80", "--variant", "x:KappaMin"], "not Setting=number")):
    try:
        bench.main(argv + ["--quiet", "--frames", "2", "--size", "16"])
        check(False, f"{expect}: bench exits")
    except SystemExit as e:
        check(expect in str(e.code), f"bench says '{expect}': {e.code}")

if failures:
    sys.exit(f"{len(failures)} check(s) failed")
print("all checks passed")
