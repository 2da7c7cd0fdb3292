"""Documentation/example.py runs: a few frames of rotation, a PNG and an EXR that hold
the surface.

    TestPythonExample.py EXAMPLE.py TEMP_DIR
"""
import os
import subprocess
import sys
import tempfile

import numpy as np
from vtkmodules.util.numpy_support import vtk_to_numpy
from vtkmodules.vtkIOImage import vtkPNGReader

FRAMES = 4
SIZE = 200
BACKGROUND = (26, 26, 38)  # the example's background (0.1, 0.1, 0.15)
MIN_SURFACE_FRACTION = 0.15  # headsq fills about a third of the view


def main():
    example, temp_dir = sys.argv[1], sys.argv[2]
    os.makedirs(temp_dir, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=temp_dir) as out:
        png = os.path.join(out, "example.png")
        exr = os.path.join(out, "example.exr")
        run = subprocess.run(
            [sys.executable, example, "--frames", str(FRAMES), "--size", str(SIZE), str(SIZE), "--png", png,
             "--exr", exr], capture_output=True, text=True, timeout=60)
        print(run.stdout)
        print(run.stderr, file=sys.stderr)
        failures = []
        if run.returncode != 0:
            failures.append("example.py exited with %d" % run.returncode)

        # One line per frame: the first fully traversed, the turning ones predicted, the
        # last (at the still update rate) fully traversed again.
        kinds = [line.split()[1] for line in run.stdout.splitlines() if line[:5].strip().isdigit()]
        print("frame kinds:", kinds)
        if len(kinds) != FRAMES + 1:
            failures.append("expected %d frame lines, got %d" % (FRAMES + 1, len(kinds)))
        elif kinds[0] != "full" or kinds[-1] != "full" or any(k != "predicted" for k in kinds[1:-1]):
            failures.append("frame kinds %s: want full, predicted..., full" % kinds)

        if not os.path.isfile(png):
            failures.append("no PNG written")
        else:
            reader = vtkPNGReader()
            reader.SetFileName(png)
            reader.Update()
            image = reader.GetOutput()
            rgb = vtk_to_numpy(image.GetPointData().GetScalars())[:, :3].astype(int)
            surface = np.any(np.abs(rgb - np.array(BACKGROUND)) > 2, axis=1)
            colours = len(np.unique(rgb[surface], axis=0))
            print("PNG %s: %d of %d pixels are surface (%.1f%%), %d distinct surface colours"
                  % (image.GetDimensions()[:2], surface.sum(), surface.size, 100.0 * surface.mean(), colours))
            if image.GetDimensions()[:2] != (SIZE, SIZE):
                failures.append("PNG is %s, not %dx%d" % (image.GetDimensions()[:2], SIZE, SIZE))
            if surface.mean() < MIN_SURFACE_FRACTION:
                failures.append("PNG is blank: %.1f%% surface pixels" % (100.0 * surface.mean()))
            if colours < 50:
                failures.append("PNG surface is flat: %d colours (no shading?)" % colours)

        if not os.path.isfile(exr):
            failures.append("no EXR written")
        else:
            with open(exr, "rb") as f:
                magic = f.read(4)
            size = os.path.getsize(exr)
            print("EXR: %d bytes" % size)
            # OpenEXR magic number 20000630; 7 float channels of 200x200 need well over 100 kB
            # uncompressed, and even compressed they are more than a header.
            if magic != b"\x76\x2f\x31\x01":
                failures.append("EXR has no OpenEXR magic number")
            if size < 10000:
                failures.append("EXR is only %d bytes" % size)

    for f in failures:
        print("FAILED:", f)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
