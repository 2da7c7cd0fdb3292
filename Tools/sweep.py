"""pbvr sweep: the runs behind Documentation/performance.md, and its plots and tables.

    ./pbvr sweep [--out Documentation/perf] [--only headline,knobs,dtheta,size,preview] [--report-only]
                 [--data-dir ../shared/data] [--quick]

Every run is one `./pbvr bench` (Tools/bench.py) in its own process, so its peak RSS is
its own; results go to OUT/data/*.json, then the plots (OUT/*.png) and the tables
(OUT/tables.md) are made from those files alone (--report-only redoes just that).

  headline  engine (iso 70) and headsq (iso 500) at 512², 1°/frame, 90 frames, every mode
            and both peers
  knobs     every volume of --data-dir at each suggested isovalue, and the analytic fields:
            kappa range, alpha, brick size, refinement iterations, normal order, linear
            intersection, threads, against full traversal of the same frames (256², 24 frames)
  dtheta    0.25°, 1°, 5°, 20° per frame on headsq, engine and the analytic sphere (384², 20 frames)
  size      256², 512², 1024², 1 and 2 threads, on headsq and engine (10 frames)
  preview   the isovalue change's preview at sample distances 1, 2, 3 and fitted to a window
            asking for 15 frames a second (predict's default, AutoAdjustPreviewSampleDistance)
            against flying edges' re-extraction, on engine (70, 180) and headsq (500, 1150)
            (512², 10 frames, then 7 isovalue changes)
Volumes missing from --data-dir are skipped with a message.
"""
import argparse
import glob
import json
import math
import os
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BENCH = os.path.join(ROOT, "Tools", "bench.py")


def plot_frame_times(ax, r, title):
    # bench.py's own plot; imported here, not at the top, because bench imports VTK and
    # pbvr, which --report-only does not need otherwise.
    sys.path.insert(0, os.path.dirname(BENCH))
    import bench
    bench.plot_frame_times(ax, r, title)

# name: mapper settings on top of predict's defaults (kappa 0.3-0.4, alpha 20, brick 8,
# refinement 3, normal order 2, exact intersection). Grouped by the knob they turn.
KNOBS = {
    "kappa": {"k0.05-0.15": "KappaMin=0.05,KappaMax=0.15", "k0.1-0.3": "KappaMin=0.1,KappaMax=0.3",
              "k0.25-0.5": "KappaMin=0.25,KappaMax=0.5",
              "k0.5-1": "KappaMin=0.5,KappaMax=1.0", "k1-2": "KappaMin=1.0,KappaMax=2.0"},
    "alpha": {"a2": "FullRefreshInterval=2", "a5": "FullRefreshInterval=5", "a10": "FullRefreshInterval=10",
              "a40": "FullRefreshInterval=40"},
    # SearchNeighbourDepths off, at this alpha and at the fifth pass's alpha 10 (its old defaults).
    "neighbours": {"nonb": "SearchNeighbourDepths=0", "nonb-a10": "SearchNeighbourDepths=0,FullRefreshInterval=10"},
    "brick": {"b4": "BrickSize=4", "b16": "BrickSize=16", "b32": "BrickSize=32"},
    "refinement": {"r0": "RefinementIterations=0", "r2": "RefinementIterations=2", "r10": "RefinementIterations=10"},
    "normals": {"n4": "NormalOrder=4"},
    # The paper's linear solve (A.1), in predict's full-traversal pixels and in full's.
    "intersection": {"linear": "IntersectionMode=0", "full-linear": "PredictionEnabled=0,IntersectionMode=0"},
    "threads": {"predict-t1": "NumberOfThreads=1", "full-t1": "PredictionEnabled=0,NumberOfThreads=1"},
}
# The preview's sample distances measured, fixed (variants previewK); predict fits its own
# to PREVIEW_RATE frames a second (a vtkRenderWindowInteractor's rate while the mouse is down).
PREVIEW_DISTANCES = (1, 2, 3)
PREVIEW_RATE = "15"
ANALYTIC = ["analytic:sphere:128", "analytic:torus:128", "analytic:marschner_lobb:64"]


def volumes(data_dir):
    """(label, path, iso) for every volume in the manifest, each suggested isovalue."""
    manifest = os.path.join(data_dir, "MANIFEST.json")
    if not os.path.exists(manifest):
        print(f"sweep: no {manifest}: the real volumes are skipped")
        return []
    with open(manifest) as f:
        m = json.load(f)
    out = []
    for name, v in sorted(m.items()):
        path = os.path.join(data_dir, v["vti"]) if "vti" in v else None
        if not path or not os.path.exists(path):
            hits = glob.glob(os.path.join(data_dir, name, "*.vti"))
            path = hits[0] if hits else None
        if not path:
            print(f"sweep: {name}: no .vti in {data_dir}, skipped")
            continue
        for iso in v["isovalues"]:
            out.append((f"{name}-{iso:g}", path, iso))
    return out


def find(label, vols):
    for v in vols:
        if v[0] == label:
            return v
    print(f"sweep: {label} is not in the data folder, skipped")
    return None


def bench(out, name, data, iso, frames, args, quick):
    path = os.path.join(out, "data", name + ".json")
    cmd = [sys.executable, BENCH, data] + (["--iso", repr(iso)] if iso is not None else []) + args + [
        "--frames", str(6 if quick else frames), "--json", path, "--quiet"]
    t0 = time.time()
    print(f"sweep: {name}: {' '.join(os.path.relpath(c, ROOT) if c.startswith(ROOT) else c for c in cmd[1:])}", flush=True)
    r = subprocess.run(cmd)
    if r.returncode:
        print(f"sweep: {name} FAILED (exit {r.returncode})", flush=True)
    else:
        print(f"sweep: {name} done in {time.time() - t0:.0f} s", flush=True)


def run_all(a):
    os.makedirs(os.path.join(a.out, "data"), exist_ok=True)
    vols = volumes(a.data_dir)
    parts = a.only.split(",")
    if "headline" in parts:
        for label in ("engine-70", "headsq-500"):
            v = find(label, vols)
            if v:
                bench(a.out, "headline_" + label, v[1], v[2], 90, ["--size", "512"], a.quick)
    if "knobs" in parts:
        variants = [f"{n}:{s}" for group in KNOBS.values() for n, s in group.items()]
        extra = sum((["--variant", x] for x in variants), [])
        targets = [(v[0], v[1], v[2]) for v in vols] + [("analytic-" + x.split(":")[1], x, None) for x in ANALYTIC]
        for label, data, iso in targets:
            bench(a.out, "knobs_" + label, data, iso, 24, ["--size", "256", "--exact-every", "8",
                                                       "--modes", "full,predict,sparse-only"] + extra, a.quick)
    if "dtheta" in parts:
        targets = [v for v in (find("headsq-500", vols), find("engine-70", vols)) if v]
        targets.append(("analytic-sphere", "analytic:sphere:128", None))
        for label, data, iso in targets:
            for d in ("0.25", "1", "5", "20"):
                bench(a.out, f"dtheta_{label}_{d}", data, iso, 20,
                      ["--size", "384", "--dtheta", d, "--exact-every", "10",
                       "--modes", "full,predict,predict-fine", "--variant", "predict-unguarded:MaximumPredictionAngle=180"],
                      a.quick)
    if "preview" in parts:
        for label in ("headsq-500", "headsq-1150", "engine-70", "engine-180"):
            v = find(label, vols)
            if v:
                # The orbit is not what is measured: 10 frames, then the isovalue changes.
                bench(a.out, "preview_" + label, v[1], v[2], 10,
                      ["--size", "512", "--modes", "full,predict,flying-edges", "--iso-changes", "7",
                       "--interactive-rate", PREVIEW_RATE] +
                      sum((["--variant", f"preview{k}:PreviewSampleDistance={k},AutoAdjustPreviewSampleDistance=0"]
                           for k in PREVIEW_DISTANCES), []),
                      a.quick)
    if "size" in parts:
        for v in (find("headsq-500", vols), find("engine-70", vols)):
            if not v:
                continue
            for s in ("256", "512", "1024"):
                bench(a.out, f"size_{v[0]}_{s}", v[1], v[2], 10,
                      ["--size", s, "--modes", "full,predict",
                       "--variant", "predict-t1:NumberOfThreads=1", "--variant", "full-t1:PredictionEnabled=0,NumberOfThreads=1"],
                      a.quick)


def load(out, prefix):
    rs = {}
    for p in sorted(glob.glob(os.path.join(out, "data", prefix + "*.json"))):
        with open(p) as f:
            rs[os.path.basename(p)[len(prefix):-5]] = json.load(f)
    return rs


def f(v, spec=".2f"):
    return "–" if v is None else format(v, spec)


def report(out):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    lines = ["# Sweep tables", "",
             "Generated by `./pbvr sweep` (Tools/sweep.py) from the JSON files in `data/`; "
             "see ../performance.md for what they mean.", ""]
    # Headline
    head = load(out, "headline_")
    if head:
        lines += ["## Headline: 512², 1°/frame, 90 frames", ""]
        for label, r in head.items():
            lines += [f"### {label} — {r['dims']} {r['scalar_type']}, iso {r['iso']:g}; commit {r['commit']}, {r['machine']}",
                      "", f"`{r['command']}`", "",
                      "| mode | mean ms | p95 ms | max ms | wall ms | samples/px | mismatch % | depth RMSE vox | p99 vox | "
                      "max vox | PSNR dB | SSIM | iso change ms |", "|" + "---|" * 13]
            for n, m in r["modes"].items():
                lines.append(f"| {n} | {m['mean_ms']:.1f} | {m['p95_ms']:.1f} | {m['max_ms']:.1f} | {m['wall_mean_ms']:.1f} | "
                             f"{f(m['samples_per_pixel'], '.1f')} | {m['mismatch_pct']:.3f} | {m['depth_rmse_vox']:.3f} | "
                             f"{m['depth_p99_vox']:.3f} | {m['depth_max_vox']:.1f} | {f(m['psnr_db'], '.1f')} | {m['ssim']:.4f} | "
                             f"{m['iso_change_ms']:.1f} |")
            fe = r["modes"].get("flying-edges")
            lines += ["", f"speed-up of predict over full (mean ms): **{r['speedup_predict_vs_full']:.2f}**; over the peers "
                      "(wall ms): " + ", ".join(f"{p} **{s:.2f}**" for p, s in r["speedup_predict_vs_peers_wall"].items())
                      + (f"; flying edges extraction {fe['extract_ms']:.0f} ms, {fe['triangles']} triangles" if fe else "")
                      + f"; peak RSS {r['peak_rss_mb']:.0f} MiB (all modes in one process)", ""]
        fig, axes = plt.subplots(1, len(head), figsize=(6.5 * len(head), 4.2), squeeze=False)
        for ax, (label, r) in zip(axes[0], head.items()):
            plot_frame_times(ax, r, f"{label}, 512², 1°/frame")
        fig.tight_layout()
        fig.savefig(os.path.join(out, "orbit.png"), dpi=100)
        plt.close(fig)
    # Knobs
    knobs = load(out, "knobs_")
    if knobs:
        group_of = {n: g for g, d in KNOBS.items() for n in d}
        group_of.update({"predict": "defaults", "sparse-only": "sparse-only", "full": "full"})
        lines += ["## Knobs: 256², 1°/frame, 24 frames; speed-up over full traversal of the same frames", "",
                  "Each cell: speed-up (mean ms of full / mean ms of the mode) · mismatch % · depth p99 (voxels). "
                  "Analytic fields also list the RMSE against the exact surface (voxels).", ""]
        names = list(next(iter(knobs.values()))["modes"])
        lines.append("| mode | settings | geometric-mean speed-up · mean mismatch % | " + " | ".join(knobs) + " |")
        lines.append("|---|---|---|" + "---|" * len(knobs))
        for n in names:
            settings = next(iter(knobs.values()))["settings"].get(n, {})
            cells, ups, mis = [], [], []
            for r in knobs.values():
                m, full = r["modes"].get(n), r["modes"]["full"]["mean_ms"]
                if not m:
                    cells.append("–")
                    continue
                ups.append(full / m["mean_ms"])
                mis.append(m["mismatch_pct"])
                c = f"{full / m['mean_ms']:.2f} · {m['mismatch_pct']:.2f} · {m['depth_p99_vox']:.2f}"
                if "exact_depth_rmse_vox" in m:
                    c += f" · ex {m['exact_depth_rmse_vox']:.3f}"
                cells.append(c)
            gm = math.exp(sum(math.log(u) for u in ups) / len(ups)) if ups else float("nan")
            lines.append(f"| {n} | {', '.join(f'{k}={v}' for k, v in settings.items()) or '–'} | "
                         f"**{gm:.2f}** · {sum(mis) / max(len(mis), 1):.2f} | " + " | ".join(cells) + " |")
        lines.append("")
        # Left: each mode's geometric-mean speed-up against its mean mismatch over all
        # volumes; right: the same on the two headline volumes.
        fig, axes = plt.subplots(1, 2, figsize=(13, 5.5))
        panels = [("all volumes", list(knobs.values()))] + [
            (k, [knobs[k]]) for k in ("engine-70", "headsq-500") if k in knobs][:1]
        if len(panels) == 1:
            panels.append((next(iter(knobs)), [next(iter(knobs.values()))]))
        colours = {}
        for ax, (title, runs) in zip(axes, panels):
            for n in names:
                if n == "full":
                    continue
                ups = [r["modes"]["full"]["mean_ms"] / r["modes"][n]["mean_ms"] for r in runs if n in r["modes"]]
                mis = [r["modes"][n]["mismatch_pct"] for r in runs if n in r["modes"]]
                if not ups:
                    continue
                x = max(sum(mis) / len(mis), 1e-3)
                y = math.exp(sum(math.log(u) for u in ups) / len(ups))
                g = group_of.get(n, "other")
                c = colours.setdefault(g, f"C{len(colours)}")
                ax.scatter(x, y, color=c, s=28, label=g if g not in ax.get_legend_handles_labels()[1] else None)
                ax.annotate(n, (x, y), fontsize=7, xytext=(3, 3), textcoords="offset points")
            ax.set_xscale("log")
            ax.axhline(1.0, color="k", lw=0.8)
            ax.set_xlabel("mean mismatch against full traversal (% of pixels, log)")
            ax.set_ylabel("speed-up over full traversal (geometric mean)")
            ax.set_title(f"{title} (256², 1°/frame); up and left is better", fontsize=10)
            ax.grid(alpha=0.3)
            ax.legend(fontsize=7)
        fig.tight_layout()
        fig.savefig(os.path.join(out, "pareto.png"), dpi=100)
        plt.close(fig)
    # dtheta
    dth = load(out, "dtheta_")
    if dth:
        lines += ["## Angle per frame: 384², 20 frames", "",
                  "| volume | dθ ° | full ms | predict ms | speed-up | mismatch % | p99 vox | predict-fine speed-up | "
                  "mismatch % | unguarded speed-up | mismatch % |", "|" + "---|" * 11]
        series = {}
        for key, r in sorted(dth.items(), key=lambda kv: (kv[0].rsplit("_", 1)[0], float(kv[0].rsplit("_", 1)[1]))):
            label, d = key.rsplit("_", 1)
            md = r["modes"]
            full = md["full"]["mean_ms"]
            series.setdefault(label, []).append((float(d), md))
            lines.append(f"| {label} | {d} | {full:.1f} | {md['predict']['mean_ms']:.1f} | {full / md['predict']['mean_ms']:.2f} | "
                         f"{md['predict']['mismatch_pct']:.3f} | {md['predict']['depth_p99_vox']:.2f} | "
                         f"{full / md['predict-fine']['mean_ms']:.2f} | {md['predict-fine']['mismatch_pct']:.3f} | "
                         f"{full / md['predict-unguarded']['mean_ms']:.2f} | {md['predict-unguarded']['mismatch_pct']:.3f} |")
        lines.append("")
        fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4.2))
        for i, (label, pts) in enumerate(series.items()):
            pts.sort(key=lambda x: x[0])
            ds = [p[0] for p in pts]
            for mode, ls in (("full", ":"), ("predict", "-"), ("predict-unguarded", "--")):
                a1.plot(ds, [p[1][mode]["mean_ms"] for p in pts], ls, color=f"C{i}", marker="o", label=f"{label} {mode}")
            a2.plot(ds, [p[1]["predict-unguarded"]["mismatch_pct"] for p in pts], "--", color=f"C{i}", marker="o",
                    label=f"{label} unguarded")
            a2.plot(ds, [p[1]["predict"]["mismatch_pct"] for p in pts], "-", color=f"C{i}", marker="o", label=f"{label} predict")
        for ax in (a1, a2):
            ax.set_xscale("log")
            ax.set_xlabel("rotation per frame (degrees)")
            ax.grid(alpha=0.3)
            ax.legend(fontsize=7)
        a1.set_ylabel("mean frame time (ms)")
        a2.set_ylabel("mismatch vs full (%)")
        fig.tight_layout()
        fig.savefig(os.path.join(out, "dtheta.png"), dpi=100)
        plt.close(fig)
    # size / threads
    sz = load(out, "size_")
    if sz:
        lines += ["## Image size and threads: 10 frames, 1°/frame", "",
                  "| volume | size | full 2 thr ms | full 1 thr ms | predict 2 thr ms | predict 1 thr ms | speed-up | "
                  "threads speed-up full / predict |", "|" + "---|" * 8]
        series = {}
        for key, r in sorted(sz.items(), key=lambda kv: (kv[0].rsplit("_", 1)[0], int(kv[0].rsplit("_", 1)[1]))):
            label, s = key.rsplit("_", 1)
            md = r["modes"]
            series.setdefault(label, []).append((int(s), md))
            lines.append(f"| {label} | {s}² | {md['full']['mean_ms']:.1f} | {md['full-t1']['mean_ms']:.1f} | "
                         f"{md['predict']['mean_ms']:.1f} | {md['predict-t1']['mean_ms']:.1f} | "
                         f"{md['full']['mean_ms'] / md['predict']['mean_ms']:.2f} | "
                         f"{md['full-t1']['mean_ms'] / md['full']['mean_ms']:.2f} / "
                         f"{md['predict-t1']['mean_ms'] / md['predict']['mean_ms']:.2f} |")
        lines.append("")
        fig, ax = plt.subplots(figsize=(7, 4.5))
        for i, (label, pts) in enumerate(series.items()):
            pts.sort(key=lambda x: x[0])
            px = [p[0] ** 2 / 1e6 for p in pts]
            for mode, ls in (("full", ":"), ("full-t1", "-."), ("predict", "-"), ("predict-t1", "--")):
                ax.plot(px, [p[1][mode]["mean_ms"] for p in pts], ls, marker="o", color=f"C{i}", label=f"{label} {mode}")
        ax.set_xlabel("megapixels")
        ax.set_ylabel("mean frame time (ms)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
        fig.tight_layout()
        fig.savefig(os.path.join(out, "scaling.png"), dpi=100)
        plt.close(fig)
    # The isovalue change's preview against its sample distance, fixed and fitted
    pv = load(out, "preview_")
    if pv:
        lines += ["## The isovalue change's preview and its sample distance: 512², medians of the changes", "",
                  "Wall times; flying edges' is its re-extraction and draw. Accuracy: the preview against `full`'s "
                  "frame of the same change. Distance \"auto\": predict's default, fitted to the window's rate "
                  "(the distances of the changes in order; the first goes by the last full frame).", "",
                  "| scene | distance | preview ms | / flying edges | settled (full) ms | mismatch % | depth p99 vox | "
                  "SSIM |", "|" + "---|" * 8]
        fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4.2))
        for i, (label, r) in enumerate(pv.items()):
            md = r["modes"]
            fe = md["flying-edges"]["iso_change_wall_ms"]
            rate = r["interactive_rate"]

            def row(name, m):
                lines.append(f"| {label} | {name} | {m['iso_change_wall_ms']:.1f} | "
                             f"{m['iso_change_wall_ms'] / fe:.3f} | {m['iso_settled_wall_ms']:.1f} | "
                             f"{m['iso_change_mismatch_pct']:.3f} | {m['iso_change_depth_p99_vox']:.2f} | "
                             f"{m['iso_change_ssim']:.3f} |")
            pts = []
            for k in PREVIEW_DISTANCES:
                m = md[f"preview{k}"]
                pts.append((k, m["iso_change_wall_ms"] / fe, m["iso_change_ssim"]))
                row(str(k), m)
            ks = [p[0] for p in pts]
            a1.plot(ks, [p[1] for p in pts], marker="o", color=f"C{i}", label=label)
            a2.plot([p[1] for p in pts], [p[2] for p in pts], marker="o", color=f"C{i}", label=label)
            for k, x, y in pts:
                a2.annotate(str(k), (x, y), fontsize=7, xytext=(3, 3), textcoords="offset points")
            auto = md["predict"]
            ds = auto["iso_change_sample_distances"]
            row(f"auto at {rate:g} frames/s: {', '.join(map(str, ds))}", auto)
            x = auto["iso_change_wall_ms"] / fe
            a1.plot([sorted(ds)[len(ds) // 2]], [x], marker="*", ms=12, color=f"C{i}", ls="")
            a2.plot([x], [auto["iso_change_ssim"]], marker="*", ms=12, color=f"C{i}", ls="")
        lines.append("")
        a1.axhline(1 / 3, color="k", lw=0.8, ls="--", label="target 1/3")
        a1.set_xlabel("preview sample distance (pixels)")
        a1.set_ylabel("preview / flying edges' re-extraction (wall)")
        a1.set_xticks(list(PREVIEW_DISTANCES))
        a2.axvline(1 / 3, color="k", lw=0.8, ls="--")
        a2.set_xlabel("preview / flying edges' re-extraction (wall)")
        a2.set_ylabel("SSIM against full's frame")
        a1.set_title("stars: the fitted distance (its median)", fontsize=10)
        a2.set_title("labels: sample distance; stars: fitted; up and left is better", fontsize=10)
        for ax in (a1, a2):
            ax.grid(alpha=0.3)
            ax.legend(fontsize=7)
        fig.tight_layout()
        fig.savefig(os.path.join(out, "preview.png"), dpi=100)
        plt.close(fig)
    with open(os.path.join(out, "tables.md"), "w") as fh:
        fh.write("\n".join(lines) + "\n")
    print(f"sweep: wrote {os.path.join(out, 'tables.md')} and the plots in {out}")


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], epilog=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--out", default=os.path.join(ROOT, "Documentation", "perf"))
    p.add_argument("--only", default="headline,knobs,dtheta,size,preview")
    p.add_argument("--data-dir", default=os.path.join(os.path.dirname(ROOT), "shared", "data"))
    p.add_argument("--report-only", action="store_true")
    p.add_argument("--quick", action="store_true", help="6 frames a run: checks the pipeline, not the figures")
    a = p.parse_args()
    if not a.report_only:
        run_all(a)
    report(a.out)


if __name__ == "__main__":
    main()
