"""pbvr bench: the speed/accuracy trade of every mode and of the peers, on one orbit.

    ./pbvr bench DATA.vti --iso V [--size 512] [--frames 90] [--dtheta 1]
                 [--axis azimuth|elevation] [--modes full,predict,...] [--variant NAME:K=V,...]
                 [--json OUT.json] [--plots DIR]
    ./pbvr bench analytic:sphere[:N] ...     an analytic field (Data/analytic.py), also
                                              measured against its exact surface

Every mode renders the same camera path in its own render window, frame by frame in
turn (so load on the machine hits all modes alike), and is compared with `full` (full
traversal every frame) on the same frame: mismatch % (pixels hit in one but not the
other), depth error in voxels over pixels hit in both (through the z-buffer, so the
peers are measured the same way), PSNR and SSIM of the colour images (scikit-image).

Timings: `mean_ms`/`p95_ms`/`max_ms` are the frame's own render time — measured in the
mapper for the pbvr modes, and as the wall time of Render() plus glFinish for the peers,
which have no such figure; `wall_mean_ms` is that wall time for every mode, the fair
figure for comparing pbvr with the peers. The first frame (no prediction) is left out.
"""
import argparse
import json
import math
import os
import platform
import resource
import subprocess
import sys
import time

import numpy as np
from vtkmodules.util.numpy_support import vtk_to_numpy
from vtkmodules.vtkCommonCore import vtkFloatArray, vtkLogger, vtkUnsignedCharArray
from vtkmodules.vtkCommonDataModel import vtkPiecewiseFunction
from vtkmodules.vtkFiltersCore import vtkFlyingEdges3D
from vtkmodules.vtkIOXML import vtkXMLImageDataReader
from vtkmodules.vtkRenderingCore import (
    vtkActor,
    vtkCamera,
    vtkColorTransferFunction,
    vtkPolyDataMapper,
    vtkRenderer,
    vtkRenderWindow,
    vtkVolume,
    vtkVolumeProperty,
)
import vtkmodules.vtkRenderingOpenGL2  # noqa: F401  (the OpenGL render window)
import vtkmodules.vtkRenderingVolumeOpenGL2  # noqa: F401  (the GPU volume mapper)
from vtkmodules.vtkRenderingVolume import vtkGPUVolumeRayCastMapper

import pbvr

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "Data"))
import analytic  # noqa: E402

COLOUR = (0.95, 0.82, 0.68)
BACKGROUND = (0.08, 0.09, 0.12)

# The built-in modes. pbvr modes carry mapper settings (Set<Name>(value)).
PBVR_MODES = {
    "full": {"PredictionEnabled": 0},
    # The mapper's defaults: kappa 0.3-0.4, alpha 20 as a rolling refresh, kept misses,
    # certified local traversal, lost hits retraversed, neighbours' depths searched, the
    # adaptive predictor.
    "predict": {},
    # The paper's algorithm: a full frame every alpha frames, every predicted miss searched
    # again, local traversal uncertified, each pixel's own value as its prediction, and the
    # linear solve of Appendix A.1 in full traversal's cells.
    "predict-paper": {"RefreshMode": 0, "KeepMisses": 0, "CertifyLocal": 0, "RetraverseLostHits": 0,
                      "SearchNeighbourDepths": 0, "FullRefreshInterval": 10, "KappaMin": 0.1,
                      "KappaMax": 0.3, "Predictor": 0, "IntersectionMode": 0},
    # The defaults without certification: faster, with Fig. 5's errors.
    "predict-uncertified": {"CertifyLocal": 0},
    "predict-fine": {"KappaMin": 0.5, "KappaMax": 1.0},
    "sparse-only": {"PredictionEnabled": 0, "SparseOnly": 1},
}
PEERS = ("vtk-gpu-iso", "flying-edges")
DEFAULT_MODES = ",".join(list(PBVR_MODES) + list(PEERS))


def parse(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter, epilog=__doc__)
    p.add_argument("data", help="a .vti file, or analytic:NAME[:N] with NAME in " + ", ".join(analytic.FIELDS))
    p.add_argument("--iso", type=float, help="isovalue (required for .vti files)")
    p.add_argument("--iso2", type=float, help="the isovalue changed to for the latency figure "
                   "(default: 5 %% of the data range above --iso, kept inside the range)")
    p.add_argument("--array", help="point-data array to render (default: the active scalars)")
    p.add_argument("--size", type=int, default=512)
    p.add_argument("--frames", type=int, default=90)
    p.add_argument("--dtheta", type=float, default=1.0, help="degrees per frame")
    p.add_argument("--axis", choices=("azimuth", "elevation"), default="azimuth")
    p.add_argument("--modes", default=DEFAULT_MODES, help="comma-separated, from: " + DEFAULT_MODES)
    p.add_argument("--variant", action="append", default=[], metavar="NAME:Setting=V,...",
                   help="an extra pbvr mode: the predict defaults with these mapper settings, "
                   "e.g. kappa-hi:KappaMin=1,KappaMax=2 (repeatable)")
    p.add_argument("--threads", type=int, default=0, help="threads of every pbvr mode (0: all cores)")
    p.add_argument("--iso-changes", type=int, default=5,
                   help="isovalue changes measured, to iso2 and back in turn (odd: ends at iso2); "
                        "the latency is their median")
    p.add_argument("--interactive-rate", type=float, default=5.0,
                   help="the window's desired update rate in the isovalue change's renders, frames a second "
                        "(default 5, ParaView's; a vtkRenderWindowInteractor asks for 15)")
    p.add_argument("--exact-every", type=int, default=5,
                   help="analytic fields: compare with the exact surface every this many frames")
    p.add_argument("--json", help="write the results here")
    p.add_argument("--plots", help="write frame-time and accuracy plots (PNG) into this folder")
    p.add_argument("--quiet", action="store_true")
    a = p.parse_args(argv)
    if not a.data.startswith("analytic:") and a.iso is None:
        p.error("--iso is required for a .vti file")
    if a.frames < 2 or a.size < 2:
        p.error("--frames and --size must be at least 2 (the first frame is not measured)")
    if not a.interactive_rate > 1.0:
        p.error("--interactive-rate must be above 1, the mapper's still rate in the isovalue change's renders")
    return a


def load(args):
    """Returns (image, label, analytic field name or None, isovalue)."""
    if args.data.startswith("analytic:"):
        parts = args.data.split(":")
        name = parts[1]
        if name not in analytic.FIELDS:
            sys.exit(f"pbvr bench: unknown analytic field '{name}' (have {', '.join(analytic.FIELDS)})")
        n = int(parts[2]) if len(parts) > 2 else 128
        iso = args.iso if args.iso is not None else analytic.FIELDS[name][1]
        return analytic.make_image(name, n), f"analytic:{name}:{n}", name, iso
    if not os.path.exists(args.data):
        sys.exit(f"pbvr bench: no such file {args.data}")
    reader = vtkXMLImageDataReader()
    reader.SetFileName(args.data)
    reader.Update()
    image = reader.GetOutput()
    if image.GetNumberOfPoints() == 0:
        sys.exit(f"pbvr bench: {args.data} holds no image data points")
    if args.array:
        if image.GetPointData().GetArray(args.array) is None:
            sys.exit(f"pbvr bench: {args.data} has no point array '{args.array}'")
        image.GetPointData().SetActiveScalars(args.array)
    if image.GetPointData().GetScalars() is None:
        sys.exit(f"pbvr bench: {args.data} has no point scalars (choose one with --array)")
    return image, os.path.basename(args.data), None, args.iso


def rss_mb():
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
    return float("nan")


def peak_rss_mb():
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def surface_property(prop):
    prop.SetAmbient(0.15)
    prop.SetDiffuse(0.75)
    prop.SetSpecular(0.25)
    prop.SetSpecularPower(20)


class Mode:
    """One mode: its own render window, renderer and camera; `render()` one frame."""

    def __init__(self, name, image, iso, size, threads, settings=None):
        self.name = name
        self.size = size
        self.renderer = vtkRenderer()
        self.renderer.SetBackground(*BACKGROUND)
        self.window = vtkRenderWindow()
        self.window.SetOffScreenRendering(1)
        self.window.SetMultiSamples(0)
        self.window.SetSize(size, size)
        self.window.AddRenderer(self.renderer)
        self.camera = self.renderer.GetActiveCamera()
        self.zbuf = vtkFloatArray()
        self.rgb = vtkUnsignedCharArray()
        self.times, self.walls, self.stats = [], [], []
        self.mapper = None
        self.gpu = None
        self.extract_ms = None
        rss0 = rss_mb()
        if name in PEERS:
            self._make_peer(name, image, iso)
        else:
            self._make_pbvr(image, iso, threads, settings or {})
        self.rss_setup = rss_mb() - rss0

    def _make_pbvr(self, image, iso, threads, settings):
        self.mapper = pbvr.vtkPredictionBufferVolumeMapper()
        self.mapper.SetInputData(image)
        self.mapper.SetNumberOfThreads(threads)
        for key, value in settings.items():
            getattr(self.mapper, "Set" + key)(value)
        self.volume_prop = self._volume_property(iso, opacity=False)
        volume = vtkVolume()
        volume.SetMapper(self.mapper)
        volume.SetProperty(self.volume_prop)
        self.renderer.AddVolume(volume)

    def _volume_property(self, iso, opacity):
        colour = vtkColorTransferFunction()
        colour.AddRGBPoint(iso, *COLOUR)
        prop = vtkVolumeProperty()
        prop.SetColor(colour)
        if opacity:
            # The GPU mapper's isosurface blend takes the surface's opacity from the
            # scalar opacity function at the isovalue: opaque everywhere.
            ramp = vtkPiecewiseFunction()
            ramp.AddPoint(-1e300, 1.0)
            ramp.AddPoint(1e300, 1.0)
            prop.SetScalarOpacity(ramp)
        prop.SetInterpolationTypeToLinear()
        prop.ShadeOn()
        surface_property(prop)
        prop.GetIsoSurfaceValues().SetValue(0, iso)
        return prop

    def _make_peer(self, name, image, iso):
        if name == "vtk-gpu-iso":
            mapper = vtkGPUVolumeRayCastMapper()
            mapper.SetInputData(image)
            mapper.SetBlendModeToIsoSurface()
            # VTK's GPU mapper writes no depth into the window; rendered to an image it
            # gives the depth of each ray's first opaque sample, which is what we compare.
            mapper.RenderToImageOn()
            self.gpu = mapper
            self.volume_prop = self._volume_property(iso, opacity=True)
            volume = vtkVolume()
            volume.SetMapper(mapper)
            volume.SetProperty(self.volume_prop)
            self.renderer.AddVolume(volume)
        else:
            self.contour = vtkFlyingEdges3D()
            self.contour.SetInputData(image)
            self.contour.SetValue(0, iso)
            self.contour.ComputeNormalsOn()
            t0 = time.perf_counter()
            self.contour.Update()
            self.extract_ms = 1000.0 * (time.perf_counter() - t0)
            self.triangles = self.contour.GetOutput().GetNumberOfCells()
            mapper = vtkPolyDataMapper()
            mapper.SetInputConnection(self.contour.GetOutputPort())
            mapper.ScalarVisibilityOff()
            actor = vtkActor()
            actor.SetMapper(mapper)
            actor.GetProperty().SetColor(*COLOUR)
            surface_property(actor.GetProperty())
            self.renderer.AddActor(actor)

    def set_iso(self, iso):
        if self.name == "flying-edges":
            self.contour.SetValue(0, iso)
        else:
            self.volume_prop.GetIsoSurfaceValues().SetValue(0, iso)

    def render(self, camera):
        """Renders one frame with `camera`; returns (frame ms, wall ms)."""
        self.camera.DeepCopy(camera)
        t0 = time.perf_counter()
        self.window.Render()
        self.window.WaitForCompletion()
        wall = 1000.0 * (time.perf_counter() - t0)
        if self.mapper is not None:
            s = self.mapper.GetLastFrameStatistics()
            self.stats.append({
                "ms": s.GetFrameTimeMs(), "kind": s.GetFrameKind(), "samples": s.GetSamples(),
                "none": s.GetPixelsNone(), "full": s.GetPixelsFull(), "sparse": s.GetPixelsSparse(),
                "local": s.GetPixelsLocal(), "kept_miss": s.GetPixelsKeptMiss(), "motion_px": s.GetMotionRadius(),
                "reprojected": s.GetReprojected(),
                "hits": s.GetHits(), "cells": s.GetCells(),
                "bricks_skipped": s.GetBricksSkipped(), "buffer_bytes": s.GetBufferBytes()})
            self.kind = s.GetFrameKind()
            self.sample_distance = s.GetSampleDistance()
            return s.GetFrameTimeMs(), wall
        return wall, wall

    def _gpu_image(self, getter):
        from vtkmodules.vtkCommonDataModel import vtkImageData
        im = vtkImageData()
        getter(im)
        a = vtk_to_numpy(im.GetPointData().GetScalars())
        return a.reshape(self.size, self.size, -1)

    def depth(self):
        n = self.size
        if self.gpu is not None:
            return self._gpu_image(self.gpu.GetDepthImage)[..., 0].astype(np.float64)
        self.window.GetZbufferData(0, 0, n - 1, n - 1, self.zbuf)
        return vtk_to_numpy(self.zbuf).reshape(n, n).copy()

    def colour(self):
        n = self.size
        if self.gpu is not None:
            # Pixels the ray caster never ran (outside the box) keep the image's clear
            # colour: the window would show its background there.
            rgb = self._gpu_image(self.gpu.GetColorImage)[..., :3]
            bg = np.rint(255.0 * np.array(BACKGROUND)).astype(np.uint8)
            return np.where((self.depth() < 1.0)[..., None], rgb, bg).astype(np.uint8)
        self.window.GetPixelData(0, 0, n - 1, n - 1, 0, self.rgb, 0)
        return vtk_to_numpy(self.rgb).reshape(n, n, 3).copy()


def unproject(camera, depth):
    """World points of window depths (rows bottom to top, square window)."""
    n = depth.shape[0]
    m = camera.GetCompositeProjectionTransformMatrix(1.0, -1, 1)
    inv = np.linalg.inv(np.array([[m.GetElement(r, c) for c in range(4)] for r in range(4)]))
    xs = (np.arange(n) + 0.5) / n * 2 - 1
    x, y = np.meshgrid(xs, xs)
    ndc = np.stack([x, y, 2 * depth - 1, np.ones_like(x)], axis=-1)
    w = ndc @ inv.T
    return w[..., :3] / w[..., 3:4]


def pixel_rays(camera, n):
    """Origin (on the near plane) and unit direction of every pixel's ray."""
    near = unproject(camera, np.zeros((n, n)))
    far = unproject(camera, np.ones((n, n)))
    d = far - near
    return near, d / np.linalg.norm(d, axis=-1, keepdims=True)


class Accuracy:
    """Accumulates one mode's per-frame errors against a reference."""

    def __init__(self):
        self.mismatch, self.errors, self.ssim = [], [], []
        self.sq, self.count = 0.0, 0

    def add(self, hit, ref_hit, dist_vox, colour=None, ref_colour=None):
        self.mismatch.append(100.0 * np.count_nonzero(hit != ref_hit) / hit.size)
        self.errors.append(dist_vox)
        if colour is not None:
            from skimage.metrics import mean_squared_error, structural_similarity
            self.sq += mean_squared_error(ref_colour, colour) * colour.size
            self.count += colour.size
            self.ssim.append(structural_similarity(ref_colour, colour, channel_axis=2, data_range=255))

    def summary(self, prefix=""):
        if not self.mismatch:
            return {}
        e = np.concatenate(self.errors) if self.errors else np.zeros(0)
        out = {
            prefix + "mismatch_pct": float(np.mean(self.mismatch)),
            prefix + "mismatch_max_pct": float(np.max(self.mismatch)),
            prefix + "depth_rmse_vox": float(np.sqrt(np.mean(e * e))) if e.size else 0.0,
            prefix + "depth_p99_vox": float(np.percentile(e, 99)) if e.size else 0.0,
            prefix + "depth_max_vox": float(e.max()) if e.size else 0.0,
        }
        if self.count:
            mse = self.sq / self.count
            # PSNR of the pooled MSE over all frames; identical images have none (null).
            out[prefix + "psnr_db"] = float(10.0 * math.log10(255.0 ** 2 / mse)) if mse > 0 else None
            out[prefix + "ssim"] = float(np.mean(self.ssim))
        return out


def camera_path(image, axis, dtheta, frames):
    """The orbit: the demo's start view (head-up for the CT volumes), then dtheta a frame.
    The clipping range is fixed from the bounding sphere so every mode's z-buffer maps to
    the same depths."""
    b = image.GetBounds()
    centre = np.array([(b[0] + b[1]) / 2, (b[2] + b[3]) / 2, (b[4] + b[5]) / 2])
    radius = 0.5 * math.sqrt((b[1] - b[0]) ** 2 + (b[3] - b[2]) ** 2 + (b[5] - b[4]) ** 2)
    cam = vtkCamera()
    cam.SetFocalPoint(*centre)
    cam.SetViewUp(0, 0, -1)
    dist = radius / math.sin(math.radians(cam.GetViewAngle() / 2)) / 1.3
    cam.SetPosition(*(centre + np.array([0, dist, 0])))
    cam.Elevation(15)
    cam.OrthogonalizeViewUp()
    cam.SetClippingRange(max(dist - 1.05 * radius, 1e-3 * dist), dist + 1.05 * radius)
    for f in range(frames):
        if f:
            if axis == "azimuth":
                cam.Azimuth(dtheta)
            else:
                cam.Elevation(dtheta)
                cam.OrthogonalizeViewUp()
        yield f, cam


def summarize_times(mode):
    t = np.array(mode.times[1:] or mode.times)
    w = np.array(mode.walls[1:] or mode.walls)
    out = {"mean_ms": float(t.mean()), "p95_ms": float(np.percentile(t, 95)), "max_ms": float(t.max()),
           "wall_mean_ms": float(w.mean()), "frame_ms": [round(x, 3) for x in mode.times]}
    if mode.stats:
        s = mode.stats[1:] or mode.stats
        pixels = mode.size * mode.size
        out["samples_per_pixel"] = float(np.mean([x["samples"] for x in s]) / pixels)
        out["pixels_by_kind"] = {k: float(np.mean([x[k] for x in s])) for k in ("none", "full", "sparse", "local", "kept_miss")}
        out["bricks_skipped"] = float(np.mean([x["bricks_skipped"] for x in s]))
        out["cells_per_frame"] = float(np.mean([x["cells"] for x in s]))
        out["hits_per_frame"] = float(np.mean([x["hits"] for x in s]))
        out["buffer_bytes"] = int(max(x["buffer_bytes"] for x in mode.stats))
        kinds = {}
        for x in mode.stats:
            kinds[x["kind"]] = kinds.get(x["kind"], 0) + 1
        out["frame_kinds"] = kinds
        out["reprojected_frames"] = sum(1 for x in mode.stats if x["reprojected"])
    else:
        out["samples_per_pixel"] = None
    return out


def run(args):
    # The mapper logs its backend choice once per mapper; one line per mode is noise here.
    vtkLogger.SetStderrVerbosity(vtkLogger.VERBOSITY_WARNING)
    image, label, field, iso = load(args)
    lo, hi = image.GetPointData().GetScalars().GetRange()
    iso2 = args.iso2 if args.iso2 is not None else min(iso + 0.05 * (hi - lo), hi - 1e-6 * (hi - lo))
    voxel = min(image.GetSpacing())
    names = [m for m in args.modes.split(",") if m]
    variants = {}
    for v in args.variant:
        name, _, rest = v.partition(":")
        settings = {}
        for kv in filter(None, rest.split(",")):
            k, _, val = kv.partition("=")
            try:
                settings[k] = float(val) if any(c in val for c in ".e") else int(val)
            except ValueError:
                sys.exit(f"pbvr bench: --variant {v}: '{kv}' is not Setting=number")
            if not hasattr(pbvr.vtkPredictionBufferVolumeMapper, "Set" + k):
                sys.exit(f"pbvr bench: --variant {v}: the mapper has no setting '{k}'")
        variants[name] = settings
        names.append(name)
    for n in names:
        if n not in PBVR_MODES and n not in PEERS and n not in variants:
            sys.exit(f"pbvr bench: unknown mode '{n}' (have {DEFAULT_MODES}, or add one with --variant)")
    if "full" not in names:
        names.insert(0, "full")  # the reference of every accuracy figure
    settings = {n: PBVR_MODES.get(n, variants.get(n)) for n in names if n not in PEERS}

    rss_start = rss_mb()
    log = (lambda *a: None) if args.quiet else (lambda *a: print(*a, flush=True))
    log(f"pbvr bench: {label} {image.GetDimensions()} {image.GetPointData().GetScalars().GetDataTypeAsString()}, "
        f"iso {iso:g} (then {iso2:g}), {args.frames} frames of {args.dtheta:g} deg {args.axis} at "
        f"{args.size}x{args.size}; modes {', '.join(names)}")
    modes = {n: Mode(n, image, iso, args.size, args.threads, settings.get(n)) for n in names}
    acc = {n: Accuracy() for n in names}
    exact = {n: Accuracy() for n in names} if field else {}
    started = time.time()
    order = list(modes.values())
    for f, cam in camera_path(image, args.axis, args.dtheta, args.frames):
        # The order turns by one mode each frame: a frame rendered right after a peer's
        # (llvmpipe's threads, caches) was measured 10-18 % slower, so no mode may always
        # follow the same one.
        k = f % len(order)
        for m in order[k:] + order[:k]:
            t, w = m.render(cam)
            m.times.append(t)
            m.walls.append(w)
        if f == 0:
            continue
        zref = modes["full"].depth()
        cref = modes["full"].colour()
        href = zref < 1.0
        pref = unproject(cam, zref)
        truth = None
        if field and f % args.exact_every == 0:
            o, d = pixel_rays(cam, args.size)
            b = image.GetBounds()
            t_hit = analytic.exact_hits(field, iso, o, d, lo=np.array(b[0::2]), hi=np.array(b[1::2]),
                                        step=voxel / 4)
            truth = (~np.isnan(t_hit), o + np.nan_to_num(t_hit)[..., None] * d)
        for n, m in modes.items():
            z = zref if n == "full" else m.depth()
            hit = z < 1.0
            p = pref if n == "full" else unproject(cam, z)
            both = hit & href
            dist = np.linalg.norm(p[both] - pref[both], axis=-1) / voxel
            acc[n].add(hit, href, dist, m.colour() if n != "full" else cref, cref)
            if truth is not None:
                th, tp = truth
                both = hit & th
                exact[n].add(hit, th, np.linalg.norm(p[both] - tp[both], axis=-1) / voxel)
        if (f + 1) % 10 == 0 or f + 1 == args.frames:
            log(f"  frame {f + 1:3d}/{args.frames}  " + "  ".join(f"{n} {m.times[-1]:.1f}" for n, m in modes.items())
                + f" ms  ({time.time() - started:.0f} s)")

    # Latency of an isovalue change: the first frame after it, same camera, rendered as a
    # dragged slider renders it, interactively (ParaView's rates by default: the window
    # asks for 5 frames a second, --interactive-rate, the mapper's still rate is 1). pbvr's
    # frame is then a sparse preview (PreviewIsovalueChanges), fitted to that rate's time
    # (AutoAdjustPreviewSampleDistance), whose accuracy against full's is measured here;
    # the frame after it, same camera, is the full one a still view gets ("settled").
    # One frame's time is noisy on a shared machine, so the isovalue goes to iso2 and back
    # --iso-changes times, the modes in turn, and each latency is the median.
    iso_acc = {n: Accuracy() for n in names}
    for m in modes.values():
        m.window.SetDesiredUpdateRate(args.interactive_rate)
        if m.mapper is not None:
            m.mapper.SetStillUpdateRate(1.0)
        m.orbit_stats, m.iso_changes, m.iso_settles, m.iso_distances = len(m.stats), [], [], []
    changes = max(1, args.iso_changes) | 1
    for c in range(changes):
        value = iso2 if c % 2 == 0 else iso
        for m in modes.values():
            m.set_iso(value)
            m.iso_changes.append(m.render(cam))
            m.iso_change_kind = m.kind if m.mapper is not None else None
            if m.mapper is not None:
                m.iso_distances.append(m.sample_distance)
            z = m.depth()
            m.iso_change_image = (z, unproject(cam, z), m.colour())
            m.iso_settles.append(m.render(cam))
            m.iso_settled_kind = m.kind if m.mapper is not None else None
        zref, pref, cref = modes["full"].iso_change_image
        for n, m in modes.items():
            z, p, col = m.iso_change_image
            both = (z < 1.0) & (zref < 1.0)
            iso_acc[n].add(z < 1.0, zref < 1.0, np.linalg.norm(p[both] - pref[both], axis=-1) / voxel, col, cref)
    for m in modes.values():
        m.iso_change = tuple(float(np.median([x[k] for x in m.iso_changes])) for k in (0, 1))
        m.iso_settled = tuple(float(np.median([x[k] for x in m.iso_settles])) for k in (0, 1))
        del m.stats[m.orbit_stats:]  # the orbit's figures are the orbit's frames only

    result = {
        "data": label, "dims": list(image.GetDimensions()),
        "scalar_type": image.GetPointData().GetScalars().GetDataTypeAsString(),
        "native_bytes": int(image.GetPointData().GetScalars().GetNumberOfValues()
                            * image.GetPointData().GetScalars().GetDataTypeSize()),
        "iso": iso, "iso2": iso2, "iso_changes": changes, "interactive_rate": args.interactive_rate, "size": args.size, "frames": args.frames,
        "dtheta": args.dtheta, "axis": args.axis, "threads": args.threads, "voxel": voxel,
        "machine": f"{platform.node()} {platform.processor() or platform.machine()}, {os.cpu_count()} cores",
        "cpu_code": pbvr.vtkPredictionBufferVolumeMapper.GetCpuCode(),
        "commit": commit(), "command": " ".join(["./pbvr", "bench"] + sys.argv[1:]),
        "peak_rss_mb": peak_rss_mb(), "rss_start_mb": rss_start, "rss_end_mb": rss_mb(),
        "settings": settings,
        "modes": {},
    }
    for n, m in modes.items():
        r = summarize_times(m)
        r.update(acc[n].summary())
        if exact:
            r.update(exact[n].summary("exact_"))
        r["iso_change_ms"], r["iso_change_wall_ms"] = m.iso_change
        r["iso_settled_ms"], r["iso_settled_wall_ms"] = m.iso_settled
        r["iso_change_walls_ms"] = [round(x[1], 3) for x in m.iso_changes]
        r.update({k: v for k, v in iso_acc[n].summary("iso_change_").items() if "psnr" not in k})
        if m.mapper is not None:
            r["iso_change_frame_kind"] = m.iso_change_kind
            r["iso_change_sample_distances"] = m.iso_distances
            r["iso_settled_frame_kind"] = m.iso_settled_kind
        r["peak_rss_mb"] = result["peak_rss_mb"]
        r["rss_added_mb"] = m.rss_setup
        if m.extract_ms is not None:
            r["extract_ms"] = m.extract_ms
            r["triangles"] = m.triangles
        if n == "vtk-gpu-iso" or n == "flying-edges":
            r["buffer_bytes"] = None
        result["modes"][n] = r
    # limit_ratio: frame time over the least a frame's hits must cost, each hit's minimum
    # samples (a bracket, the refinement, a gradient) at the measured cost of one sample,
    # spread over the threads.
    sampler = next((m.mapper for m in modes.values() if m.mapper is not None), None)
    sample_ns = sampler.MeasureSampleCost(200000) if sampler is not None else None
    result["sample_ns"] = sample_ns
    threads = args.threads or os.cpu_count()
    pixels = args.size * args.size
    for n, m in modes.items():
        r = result["modes"][n]
        if m.mapper is None:
            continue
        per_hit = m.mapper.GetMinimumSamplesPerHit()
        least_ms = r["hits_per_frame"] * per_hit * sample_ns * 1e-6 / threads
        r["limit_ratio"] = r["mean_ms"] / least_ms if least_ms > 0 else None
        # Memory the mapper holds beyond the volume it samples in place: its buffers and
        # bricks, and the opaque depth it reads back (4 bytes a pixel).
        r["memory_bytes"] = r["buffer_bytes"] + 4 * pixels
        r["memory_limit_bytes"] = int(0.25 * result["native_bytes"] + 64 * pixels)
    md = result["modes"]
    result["targets"] = targets(result)
    if "predict" in md:
        result["speedup_predict_vs_full"] = md["full"]["mean_ms"] / md["predict"]["mean_ms"]
        result["speedup_predict_vs_peers_wall"] = {
            p: md[p]["wall_mean_ms"] / md["predict"]["wall_mean_ms"] for p in PEERS if p in md}
    return result


def targets(r):
    """The issue's targets, each with the figure of this run: predict against the peers
    and full, its accuracy against full, the latency of an isovalue change, frame-time
    spikes and memory. A target whose modes were not run is left out. The frame-time
    targets also say the limit_ratio at which predict would meet them."""
    md, out = r["modes"], []

    def add(name, value, limit, below=True, budget_ms=None):
        t = {"target": name, "value": value, "limit": limit,
             "met": bool(value <= limit) if below else bool(value >= limit)}
        # How far a frame-time target is, in the unit of the stretch figure: the limit_ratio
        # at which predict's mean frame would meet it, its time outside the mapper (wall -
        # mean) staying what it was. Below 1 it cannot be met at this run's sample cost
        # by any frame that samples each hit the minimum number of times.
        if budget_ms is not None and p.get("limit_ratio"):
            t["limit_ratio_needed"] = budget_ms / (p["mean_ms"] / p["limit_ratio"])
        out.append(t)

    p = md.get("predict")
    if not p:
        return out
    outside = p["wall_mean_ms"] - p["mean_ms"]
    if "flying-edges" in md:
        fe = md["flying-edges"]["wall_mean_ms"]
        add("predict / flying-edges frame time (wall)", p["wall_mean_ms"] / fe, 1 / 3, budget_ms=fe / 3 - outside)
        add("predict / flying-edges isovalue change (wall)",
            p["iso_change_wall_ms"] / md["flying-edges"]["iso_change_wall_ms"], 1 / 3)
        # The same with the full frame that follows (what a still view costs).
        add("  the full frame after it (wall)",
            p["iso_settled_wall_ms"] / md["flying-edges"]["iso_change_wall_ms"], 1 / 3)
    if "vtk-gpu-iso" in md:
        gpu = md["vtk-gpu-iso"]["wall_mean_ms"]
        add("predict / vtk-gpu-iso frame time (wall)", p["wall_mean_ms"] / gpu, 1 / 20, budget_ms=gpu / 20 - outside)
    add("full / predict frame time", md["full"]["mean_ms"] / p["mean_ms"], 3.0, below=False,
        budget_ms=md["full"]["mean_ms"] / 3)
    add("predict mismatch vs full (%)", p["mismatch_pct"], 0.5)
    add("predict depth p99 vs full (voxels)", p["depth_p99_vox"], 0.5)
    add("predict p95 / mean frame time", p["p95_ms"] / p["mean_ms"], 1.5)
    add("predict memory beyond the volume (MiB)", p["memory_bytes"] / 2**20, p["memory_limit_bytes"] / 2**20)
    if p.get("limit_ratio") is not None:
        add("predict limit_ratio (stretch)", p["limit_ratio"], 2.0)
    return out


def commit():
    try:
        return subprocess.run(["git", "-C", ROOT, "rev-parse", "--short", "HEAD"], capture_output=True,
                              text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def fmt(v, spec):
    return "-" if v is None else format(v, spec)


def print_table(r):
    print()
    exact = any("exact_depth_rmse_vox" in m for m in r["modes"].values())
    head = (f"{'mode':<16}{'mean ms':>9}{'p95':>8}{'max':>8}{'wall ms':>9}{'spp':>7}{'mismatch%':>10}"
            f"{'rmse vox':>9}{'p99 vox':>9}{'max vox':>9}{'PSNR':>7}{'SSIM':>7}{'iso ms':>8}")
    if exact:
        head += f"{'exact rmse':>11}{'exact p99':>10}"
    print(head)
    for n, m in r["modes"].items():
        line = (f"{n:<16}{m['mean_ms']:9.1f}{m['p95_ms']:8.1f}{m['max_ms']:8.1f}{m['wall_mean_ms']:9.1f}"
                f"{fmt(m['samples_per_pixel'], '.1f'):>7}{fmt(m.get('mismatch_pct'), '.3f'):>10}"
                f"{fmt(m.get('depth_rmse_vox'), '.4f'):>9}{fmt(m.get('depth_p99_vox'), '.3f'):>9}"
                f"{fmt(m.get('depth_max_vox'), '.2f'):>9}{fmt(m.get('psnr_db'), '.1f'):>7}"
                f"{fmt(m.get('ssim'), '.4f'):>7}{m['iso_change_ms']:8.1f}")
        if exact:
            line += f"{fmt(m.get('exact_depth_rmse_vox'), '.4f'):>11}{fmt(m.get('exact_depth_p99_vox'), '.3f'):>10}"
        print(line)
    p = r["modes"].get("predict")
    if p and "iso_change_mismatch_pct" in p:
        print(f"\nisovalue change at {r['interactive_rate']:g} frames/s, predict: {p['iso_change_frame_kind']} "
              f"{p['iso_change_ms']:.1f} ms at sample distances {p['iso_change_sample_distances']} (mismatch "
              f"{p['iso_change_mismatch_pct']:.3f} %, depth p99 {p['iso_change_depth_p99_vox']:.3f} voxels against "
              f"full's), then {p['iso_settled_frame_kind']} {p['iso_settled_ms']:.1f} ms")
    fe = r["modes"].get("flying-edges")
    if fe:
        print(f"\nflying-edges: extraction {fe['extract_ms']:.1f} ms ({fe['triangles']} triangles), then "
              f"{fe['mean_ms']:.1f} ms a frame; isovalue change (re-extract + render) {fe['iso_change_ms']:.1f} ms")
    if "speedup_predict_vs_full" in r:
        print(f"speed-up of predict over full (mean_ms): {r['speedup_predict_vs_full']:.2f}")
        for p, s in r["speedup_predict_vs_peers_wall"].items():
            print(f"speed-up of predict over {p} (wall ms): {s:.2f}")
    print(f"peak RSS {r['peak_rss_mb']:.0f} MiB (process, all modes); volume {r['native_bytes'] / 2**20:.1f} MiB native")
    if r.get("sample_ns"):
        print(f"one sample: {r['sample_ns']:.1f} ns on one thread; limit_ratio "
              + ", ".join(f"{n} {m['limit_ratio']:.2f}" for n, m in r["modes"].items() if m.get("limit_ratio")))
    if r.get("targets"):
        print("\ntargets (issue 8):")
        for t in r["targets"]:
            need = (f"; met at limit_ratio {t['limit_ratio_needed']:.2f}" if "limit_ratio_needed" in t else "")
            print(f"  {'met   ' if t['met'] else 'MISSED'} {t['target']:<48} {t['value']:9.3f}  (limit {t['limit']:.3f}{need})")


def plot_frame_times(ax, r, title):
    """Every mode's frame time over the orbit (the first, unmeasured frame left out)."""
    for n, m in r["modes"].items():
        ax.plot(range(1, len(m["frame_ms"])), m["frame_ms"][1:], label=n, lw=1.1)
    ax.set_yscale("log")
    ax.set_xlabel("frame of the orbit")
    ax.set_ylabel("frame time (ms)")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)


def plots(r, folder):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    os.makedirs(folder, exist_ok=True)
    fig, ax = plt.subplots(figsize=(8, 4.5))
    plot_frame_times(ax, r, f"{r['data']} iso {r['iso']:g}, {r['size']}², {r['dtheta']:g}°/frame")
    fig.tight_layout()
    fig.savefig(os.path.join(folder, "frame_times.png"), dpi=110)
    plt.close(fig)
    fig, ax = plt.subplots(figsize=(6, 4.5))
    full = r["modes"]["full"]["mean_ms"]
    for n, m in r["modes"].items():
        ax.scatter(m.get("mismatch_pct", 0.0), full / m["mean_ms"], label=n)
    ax.set_xlabel("mismatch vs full (% of pixels)")
    ax.set_ylabel("speed-up over full (mean ms)")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(os.path.join(folder, "speedup_vs_mismatch.png"), dpi=110)
    plt.close(fig)


def main(argv=None):
    args = parse(argv)
    r = run(args)
    if not args.quiet:
        print_table(r)
    if args.json:
        os.makedirs(os.path.dirname(os.path.abspath(args.json)), exist_ok=True)
        with open(args.json, "w") as f:
            json.dump(r, f, indent=1)
        if not args.quiet:
            print(f"wrote {args.json}")
    if args.plots:
        plots(r, args.plots)
    return r


if __name__ == "__main__":
    main()
