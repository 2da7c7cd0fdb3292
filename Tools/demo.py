"""pbvr demo: a 1-degree-per-frame orbit of a real volume, with the prediction buffer and
with full traversal every frame, side by side.

    ./pbvr demo [--data FILE.vti] [--iso V] [--frames 90] [--size 512] [--out DIR]

Writes every frame of both modes, the prediction-buffer image of the last predicted
frame and one OpenEXR frame into the output folder, and prints per mode the mean and
95th-percentile frame time (the mapper's own time per frame), the speed-up, and the
accuracy of the predicted frames against full traversal of the same camera: mismatch %
(pixels whose hit/miss differs) and depth error in voxels over pixels both hit.
"""
import argparse
import os
import sys
import time

import numpy as np
from vtkmodules.util.numpy_support import vtk_to_numpy
from vtkmodules.vtkCommonCore import vtkFloatArray
from vtkmodules.vtkIOImage import vtkPNGWriter
from vtkmodules.vtkIOXML import vtkXMLImageDataReader
from vtkmodules.vtkRenderingCore import (
    vtkColorTransferFunction,
    vtkRenderer,
    vtkRenderWindow,
    vtkVolume,
    vtkVolumeProperty,
    vtkWindowToImageFilter,
)
import vtkmodules.vtkRenderingOpenGL2  # noqa: F401  (the OpenGL render window)

import pbvr

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def parse():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--data", default=os.path.join(ROOT, "Data", "headsq", "headsq.vti"))
    p.add_argument("--iso", type=float, default=500.0, help="isovalue (default 500: headsq skin)")
    p.add_argument("--frames", type=int, default=90)
    p.add_argument("--dtheta", type=float, default=1.0, help="degrees of azimuth per frame")
    p.add_argument("--size", type=int, default=512)
    p.add_argument("--out", default=os.path.join(ROOT, "build", "demo"))
    p.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                   help="a mapper setting for the predicted view, e.g. --set KappaMax=0.5 (repeatable)")
    p.add_argument("--no-frames", action="store_true", help="do not write the per-frame PNGs")
    return p.parse_args()


class View:
    """One render window with one mapper; `predict` switches the prediction buffer."""

    def __init__(self, image, iso, size, predict):
        self.mapper = pbvr.vtkPredictionBufferVolumeMapper()
        self.mapper.SetInputData(image)
        self.mapper.SetPredictionEnabled(predict)
        colour = vtkColorTransferFunction()
        colour.AddRGBPoint(iso, 0.95, 0.82, 0.68)
        prop = vtkVolumeProperty()
        prop.SetColor(colour)
        prop.ShadeOn()
        prop.SetAmbient(0.15)
        prop.SetDiffuse(0.75)
        prop.SetSpecular(0.25)
        prop.SetSpecularPower(20)
        prop.GetIsoSurfaceValues().SetValue(0, iso)
        self.volume = vtkVolume()
        self.volume.SetMapper(self.mapper)
        self.volume.SetProperty(prop)
        self.renderer = vtkRenderer()
        self.renderer.AddVolume(self.volume)
        self.renderer.SetBackground(0.08, 0.09, 0.12)
        self.window = vtkRenderWindow()
        self.window.SetOffScreenRendering(1)
        self.window.SetMultiSamples(0)  # the same image, without llvmpipe's 15-18 ms a frame
        self.window.SetSize(size, size)
        self.window.AddRenderer(self.renderer)
        cam = self.renderer.GetActiveCamera()
        cam.SetViewUp(0, 0, -1)
        cam.SetPosition(0, 1, 0)
        self.renderer.ResetCamera()
        cam.Elevation(15)
        cam.Dolly(1.3)
        self.renderer.ResetCameraClippingRange()
        self.size = size
        self.zbuf = vtkFloatArray()

    def render(self):
        self.window.Render()
        return self.mapper.GetLastFrameStatistics()

    def depth(self):
        self.window.GetZbufferData(0, 0, self.size - 1, self.size - 1, self.zbuf)
        return vtk_to_numpy(self.zbuf).reshape(self.size, self.size).copy()

    def write_png(self, path, image=None):
        writer = vtkPNGWriter()
        writer.SetFileName(path)
        if image is None:
            grab = vtkWindowToImageFilter()
            grab.SetInput(self.window)
            # Read the frame just rendered: a re-render would be a still (full) frame and
            # would reset the periodic refresh.
            grab.ShouldRerenderOff()
            grab.ReadFrontBufferOff()
            grab.Update()
            writer.SetInputConnection(grab.GetOutputPort())
        else:
            writer.SetInputData(image)
        writer.Write()


def world_points(cam, aspect, depth):
    """Unprojects window depths (rows bottom to top) to world points."""
    n = depth.shape[0]
    m = cam.GetCompositeProjectionTransformMatrix(aspect, -1, 1)
    mat = np.array([[m.GetElement(r, c) for c in range(4)] for r in range(4)])
    inv = np.linalg.inv(mat)
    xs = (np.arange(n) + 0.5) / n * 2 - 1
    x, y = np.meshgrid(xs, xs)
    ndc = np.stack([x, y, 2 * depth - 1, np.ones_like(x)], axis=-1)
    w = ndc @ inv.T
    return w[..., :3] / w[..., 3:4]


def main():
    args = parse()
    if not os.path.exists(args.data):
        sys.exit(f"pbvr demo: no such dataset {args.data}")
    os.makedirs(args.out, exist_ok=True)
    reader = vtkXMLImageDataReader()
    reader.SetFileName(args.data)
    reader.Update()
    image = reader.GetOutput()
    voxel = min(image.GetSpacing())
    print(f"pbvr demo: {os.path.relpath(args.data, ROOT)} {image.GetDimensions()}, isovalue {args.iso:g}, "
          f"{args.frames} frames of {args.dtheta:g} deg at {args.size}x{args.size}; output in {args.out}",
          flush=True)

    predicted, full = View(image, args.iso, args.size, True), View(image, args.iso, args.size, False)
    for setting in args.set:
        name, _, value = setting.partition("=")
        getattr(predicted.mapper, "Set" + name)(float(value) if "." in value else int(value))
    times = {"predict": [], "full": []}
    mismatch, depth_err = [], []
    kinds = {}
    last_predicted = 0
    started = time.time()
    for f in range(args.frames):
        for v in (predicted, full):
            v.renderer.GetActiveCamera().Azimuth(args.dtheta if f else 0.0)
            v.renderer.ResetCameraClippingRange()
        sp = predicted.render()
        kind = sp.GetFrameKind()
        kinds[kind] = kinds.get(kind, 0) + 1
        times["predict"].append(sp.GetFrameTimeMs())
        times["full"].append(full.render().GetFrameTimeMs())
        if sp.GetPredicted():
            zp, zf = predicted.depth(), full.depth()
            hp, hf = zp < 1.0, zf < 1.0
            mismatch.append(100.0 * np.count_nonzero(hp != hf) / hp.size)
            both = hp & hf
            if np.any(both):
                cam = predicted.renderer.GetActiveCamera()
                d = np.linalg.norm(world_points(cam, 1.0, zp)[both] - world_points(cam, 1.0, zf)[both], axis=-1)
                depth_err.append(d / voxel)
            last_predicted = f
        if not args.no_frames:
            predicted.write_png(os.path.join(args.out, f"predict_{f:03d}.png"))
            full.write_png(os.path.join(args.out, f"full_{f:03d}.png"))
        if (f + 1) % 10 == 0 or f + 1 == args.frames:
            print(f"  frame {f + 1:3d}/{args.frames}  predict {times['predict'][-1]:7.1f} ms  "
                  f"full {times['full'][-1]:7.1f} ms  ({time.time() - started:5.1f} s)", flush=True)

    predicted.write_png(os.path.join(args.out, "prediction_buffer.png"), predicted.mapper.GetPredictionImage())
    predicted.mapper.WriteFrameEXR(os.path.join(args.out, "frame.exr"))

    # The first frame has no prediction in either mode; leave it out of the timings.
    stats = {m: np.array(t[1:]) for m, t in times.items()}
    errs = np.concatenate(depth_err) if depth_err else np.zeros(1)
    print()
    print(f"{'mode':<10}{'mean ms':>10}{'p95 ms':>10}{'speed-up':>10}")
    for m in ("full", "predict"):
        t = stats[m]
        print(f"{m:<10}{t.mean():10.1f}{np.percentile(t, 95):10.1f}{stats['full'].mean() / t.mean():10.2f}")
    print()
    print(f"predicted frames: {len(mismatch)} of {args.frames} ({', '.join(f'{k}: {n}' for k, n in kinds.items())})")
    if mismatch:
        print(f"mismatch vs full traversal: mean {np.mean(mismatch):.3f} %, max {np.max(mismatch):.3f} %")
        print(f"depth error (voxels, pixels hit in both): mean {errs.mean():.4f}, "
              f"p99 {np.percentile(errs, 99):.4f}, max {errs.max():.4f}")
    print(f"\nwrote {0 if args.no_frames else 2 * args.frames} frames, prediction_buffer.png (frame {last_predicted + 1}) and frame.exr "
          f"to {args.out}")


if __name__ == "__main__":
    main()
