"""Helpers shared by the ParaView tests (imported by pvbatch, pvpython and python3)."""
import os
import shutil

import numpy as np

PLUGIN_NAME = "PredictionBufferIsosurface"
REPRESENTATION = "Prediction Buffer Isosurface"

# The image comparison of the project's other image tests (Testing/Python): vtkImageDifference's
# thresholded error below 0.05, and at most 1 % of the pixels off by more than 8 levels.
# The pbvr image is computed on the CPU, so it is the same on any OpenGL; the per-pixel
# bound catches what the forgiving vtkImageDifference metric lets through (an isovalue a
# few percent off scores 0 there).
THRESHOLD = 0.05
MAX_LEVELS = 8
MAX_CHANGED_FRACTION = 0.01


def plugin_library(plugin_dir):
    path = os.path.join(plugin_dir, PLUGIN_NAME + ".so")
    if not os.path.isfile(path):
        raise SystemExit("plugin not built: %s" % path)
    return path


def read_png(path):
    """RGB pixels of a PNG as an (h, w, 3) int array, row 0 at the top."""
    from vtkmodules.vtkIOImage import vtkPNGReader
    from vtkmodules.util.numpy_support import vtk_to_numpy

    r = vtkPNGReader()
    r.SetFileName(path)
    r.Update()
    img = r.GetOutput()
    w, h, _ = img.GetDimensions()
    a = vtk_to_numpy(img.GetPointData().GetScalars()).reshape(h, w, -1)
    return a[::-1, :, :3].astype(np.int32)


def changed_fraction(a, b, levels=MAX_LEVELS):
    """Fraction of pixels whose largest channel difference exceeds `levels`."""
    return float(np.mean(np.abs(a - b).max(axis=2) > levels))


def foreground_fraction(a, background):
    """Fraction of pixels that differ from the background colour (0..255 RGB)."""
    return float(np.mean(np.abs(a - np.asarray(background)).max(axis=2) > 2))


def compare_with_baseline(png, baseline_dir, temp_dir):
    """Compares `png` with the baseline of the same name: vtkTesting's image difference
    and the per-pixel bound. A missing baseline: the image is copied to `temp_dir` and
    the comparison fails. Returns a string describing the failure, or None."""
    from vtkmodules.vtkIOImage import vtkPNGReader
    from vtkmodules.vtkTestingRendering import vtkTesting

    name = os.path.basename(png)
    baseline = os.path.join(os.path.abspath(baseline_dir), name)
    temp_dir = os.path.abspath(temp_dir)
    os.makedirs(temp_dir, exist_ok=True)
    if not os.path.isfile(baseline):
        kept = os.path.join(temp_dir, name)
        if os.path.abspath(png) != os.path.abspath(kept):
            shutil.copy(png, kept)
        return "no baseline %s (the image is in %s)" % (baseline, temp_dir)
    t = vtkTesting()
    for arg in ("-V", baseline, "-T", temp_dir):
        t.AddArgument(arg)
    reader = vtkPNGReader()
    reader.SetFileName(png)
    if t.RegressionTest(reader, THRESHOLD) != vtkTesting.PASSED:
        return "%s: image difference above %g (see %s)" % (name, THRESHOLD, temp_dir)
    a, b = read_png(png), read_png(baseline)
    if a.shape != b.shape:
        return "%s: size %s, baseline %s" % (name, a.shape, b.shape)
    f = changed_fraction(a, b)
    print("%s: %.3f %% of pixels off by more than %d levels (bound %.1f %%)"
          % (name, 100 * f, MAX_LEVELS, 100 * MAX_CHANGED_FRACTION))
    if f > MAX_CHANGED_FRACTION:
        return "%s: %.2f %% of pixels differ by more than %d levels" % (name, 100 * f, MAX_LEVELS)
    return None
