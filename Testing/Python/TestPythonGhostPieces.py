"""Ghost cells are sampled but never drawn: headsq (iso 500) cut into two pieces across z,
each with 3 ghost layers of the other, drawn as two volumes in one renderer, gives the
picture of the whole volume, the cut included. Without ghost cells (pieces that only share
the cut plane, as a parallel reader delivers them without ghost levels) the rows at the
cut differ, normals being clamped at each piece's face: the control that shows the check
can fail.

    TestPythonGhostPieces.py DATA_DIR
"""
import os
import sys

import numpy as np
from vtkmodules.util.numpy_support import numpy_to_vtk, vtk_to_numpy
from vtkmodules.vtkCommonDataModel import vtkDataSetAttributes
from vtkmodules.vtkImagingCore import vtkExtractVOI
from vtkmodules.vtkIOXML import vtkXMLImageDataReader
from vtkmodules.vtkRenderingCore import (
    vtkColorTransferFunction,
    vtkRenderer,
    vtkRenderWindow,
    vtkVolume,
    vtkVolumeProperty,
    vtkWindowToImageFilter,
)
import vtkmodules.vtkRenderingOpenGL2  # noqa: F401

import pbvr

CUT, GHOSTS, SIZE = 46, 3, 300

reader = vtkXMLImageDataReader()
reader.SetFileName(os.path.join(sys.argv[1], "headsq", "headsq.vti"))
reader.Update()
whole = reader.GetOutput()
ext = whole.GetExtent()


def piece(k0, k1, own0, own1, ghost_array):
    voi = vtkExtractVOI()
    voi.SetInputData(whole)
    voi.SetVOI(ext[0], ext[1], ext[2], ext[3], k0, k1)
    voi.Update()
    p = voi.GetOutput()
    if ghost_array:
        # Cells outside [own0, own1] in z are the other piece's: duplicate cells.
        g = np.zeros((k1 - k0, ext[3] - ext[2], ext[1] - ext[0]), dtype=np.uint8)
        g[: own0 - k0] = vtkDataSetAttributes.DUPLICATECELL
        g[own1 - k0:] = vtkDataSetAttributes.DUPLICATECELL
        a = numpy_to_vtk(g.ravel(), deep=True)
        a.SetName(vtkDataSetAttributes.GhostArrayName())
        p.GetCellData().AddArray(a)
    return p


def render(datas):
    ren = vtkRenderer()
    ren.SetBackground(0, 0, 0)
    for d in datas:
        m = pbvr.vtkPredictionBufferVolumeMapper()
        m.SetInputData(d)
        prop = vtkVolumeProperty()
        c = vtkColorTransferFunction()
        c.AddRGBPoint(0, 0.9, 0.9, 0.9)
        prop.SetColor(c)
        prop.ShadeOn()
        prop.GetIsoSurfaceValues().SetValue(0, 500.0)
        v = vtkVolume()
        v.SetMapper(m)
        v.SetProperty(prop)
        ren.AddVolume(v)
    win = vtkRenderWindow()
    win.SetOffScreenRendering(1)
    win.SetSize(SIZE, SIZE)
    win.AddRenderer(ren)
    # Edge on to the cut (z planes), looking along +y with -z up.
    b = whole.GetBounds()
    c = [(b[0] + b[1]) / 2, (b[2] + b[3]) / 2, (b[4] + b[5]) / 2]
    cam = ren.GetActiveCamera()
    cam.SetFocalPoint(c)
    cam.SetPosition(c[0], c[1] - 1000, c[2])
    cam.SetViewUp(0, 0, -1)
    ren.ResetCamera(b)
    win.Render()
    w2i = vtkWindowToImageFilter()
    w2i.SetInput(win)
    w2i.Update()
    img = w2i.GetOutput()
    a = vtk_to_numpy(img.GetPointData().GetScalars()).reshape(SIZE, SIZE, -1)[:, :, :3].astype(int)
    # The row of the cut plane, from its projection.
    ren.SetWorldPoint(c[0], c[1], whole.GetOrigin()[2] + CUT * whole.GetSpacing()[2], 1)
    ren.WorldToDisplay()
    return a, int(round(ren.GetDisplayPoint()[1]))


one, row = render([whole])
lo, hi = (CUT - GHOSTS, ext[5]), (ext[4], CUT + GHOSTS)
ghosted, _ = render([piece(ext[4], hi[1], ext[4], CUT, True), piece(lo[0], ext[5], CUT, ext[5], True)])
control, _ = render([piece(ext[4], CUT, ext[4], CUT, False), piece(CUT, ext[5], CUT, ext[5], False)])

band = slice(row - 3, row + 4)
failures = []


def report(name, img, want_equal):
    d = np.abs(img - one).max(axis=2)
    seam = float(np.mean(d[band] > 8))
    print("%s: whole image %.3f %% of pixels off by more than 8 levels (max %d); cut rows %d..%d: %.2f %% (max %d)"
          % (name, 100 * np.mean(d > 8), d.max(), band.start, band.stop - 1, 100 * seam, d[band].max()))
    ok = (np.mean(d > 8) <= 0.001 and seam <= 0.005) if want_equal else seam > 0.02
    if not ok:
        failures.append(name)


covered = float(np.mean(one[band].max(axis=2) > 0))
print("the surface crosses the cut rows in %.1f %% of their pixels" % (100 * covered))
if covered < 0.2:
    failures.append("the surface does not cross the cut rows")
report("pieces with ghost cells", ghosted, True)
report("control: pieces that only share the cut plane, no ghost cells", control, False)
if failures:
    print("FAILED:", failures)
    sys.exit(1)
print("all checks passed")
