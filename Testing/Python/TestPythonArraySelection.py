"""The scalars come from the standard array-selection API, in their native type, and bad
input gets an error and a blank frame, after which valid input renders again.

Two point arrays hold distance fields of different offsets, so the isosurface at 0 is a
sphere of radius 10 in "small" and 20 in "large": the hit count tells which array was
rendered (pi r^2 in pixels, up to the projection)."""
import math
import sys
import unittest

import numpy as np
from vtkmodules.util.numpy_support import numpy_to_vtk
from vtkmodules.vtkCommonCore import vtkCommand
from vtkmodules.vtkCommonDataModel import vtkImageData, vtkPolyData
from vtkmodules.vtkRenderingCore import (
    vtkColorTransferFunction,
    vtkRenderer,
    vtkRenderWindow,
    vtkVolume,
    vtkVolumeProperty,
)
import vtkmodules.vtkRenderingOpenGL2  # noqa: F401

import pbvr

N = 48


def distance_image():
    image = vtkImageData()
    image.SetDimensions(N, N, N)
    i, j, k = np.meshgrid(np.arange(N), np.arange(N), np.arange(N), indexing="ij")
    r = np.sqrt((i - 23.5) ** 2 + (j - 23.5) ** 2 + (k - 23.5) ** 2).transpose(2, 1, 0).ravel()
    for name, radius, dtype in (("small", 10, np.float32), ("large", 20, np.int16)):
        a = numpy_to_vtk(np.ascontiguousarray((r - radius).astype(dtype)), deep=True)
        a.SetName(name)
        image.GetPointData().AddArray(a)
    return image


class Scene:
    def __init__(self):
        self.mapper = pbvr.vtkPredictionBufferVolumeMapper()
        self.errors = []
        self.mapper.AddObserver(vtkCommand.ErrorEvent, lambda o, e: self.errors.append(e))
        prop = vtkVolumeProperty()
        colour = vtkColorTransferFunction()
        colour.AddRGBPoint(0.0, 1.0, 1.0, 1.0)
        prop.SetColor(colour)
        prop.GetIsoSurfaceValues().SetValue(0, 0.0)
        volume = vtkVolume()
        volume.SetMapper(self.mapper)
        volume.SetProperty(prop)
        self.renderer = vtkRenderer()
        self.renderer.AddVolume(volume)
        self.window = vtkRenderWindow()
        self.window.SetOffScreenRendering(1)
        self.window.SetSize(200, 200)
        self.window.AddRenderer(self.renderer)
        cam = self.renderer.GetActiveCamera()
        cam.SetFocalPoint(23.5, 23.5, 23.5)
        cam.SetPosition(23.5, 23.5, 23.5 + 200)
        cam.SetViewAngle(30)
        cam.SetClippingRange(100, 300)  # fixed: there are no bounds to reset it from yet

    def hits(self):
        self.errors.clear()
        self.window.Render()
        return self.mapper.GetLastFrameStatistics().GetHits()


class TestArraySelection(unittest.TestCase):
    def test_rays_stop_at_opaque_geometry(self):
        # An opaque plane between the camera and the sphere: no ray may reach the
        # surface, and none reads a cell; in a single-sample window and in VTK's default
        # multisampled one (whose depth the mapper resolves before reading it).
        for samples in (0, 4):
            with self.subTest(samples=samples):
                self.opaque_plane_stops_rays(samples)

    def opaque_plane_stops_rays(self, samples):
        from vtkmodules.vtkFiltersSources import vtkPlaneSource
        from vtkmodules.vtkRenderingCore import vtkActor, vtkPolyDataMapper
        s = Scene()
        s.window.SetMultiSamples(samples)
        image = distance_image()
        image.GetPointData().SetActiveScalars("large")
        s.mapper.SetInputData(image)
        free = s.hits()
        self.assertGreater(free, 1000)
        plane = vtkPlaneSource()
        plane.SetOrigin(-100, -100, 100)
        plane.SetPoint1(150, -100, 100)
        plane.SetPoint2(-100, 150, 100)
        wall = vtkActor()
        mapper = vtkPolyDataMapper()
        mapper.SetInputConnection(plane.GetOutputPort())
        wall.SetMapper(mapper)
        s.renderer.AddActor(wall)
        self.assertEqual(s.hits(), 0)
        self.assertEqual(s.mapper.GetLastFrameStatistics().GetCells(), 0)
        wall.SetPosition(0, 0, -400)  # behind the far plane: out of the picture again
        self.assertEqual(s.hits(), free)

    def test_select_scalar_array_by_name(self):
        s = Scene()
        s.mapper.SetInputData(distance_image())
        s.mapper.SetScalarModeToUsePointFieldData()
        # Pixels per voxel at the focal distance: the view is 2 d tan(15 deg) wide.
        ppv = 200 / (2 * 200 * math.tan(math.radians(15)))
        for name, radius in (("small", 10), ("large", 20), ("small", 10)):
            s.mapper.SelectScalarArray(name)
            expected = math.pi * (radius * ppv) ** 2
            got = s.hits()
            self.assertEqual(s.errors, [])
            # The sphere is nearer than the focal plane, so it covers a little more.
            self.assertGreater(got, 0.95 * expected, name)
            self.assertLess(got, 1.25 * expected, name)
            # Changing the array is a data change: the frame is fully traversed.
            self.assertNotEqual(s.mapper.GetLastFrameStatistics().GetFrameKind(), "predicted")

    def test_bad_input_errors_then_recovers(self):
        s = Scene()
        good = distance_image()
        good.GetPointData().SetActiveScalars("large")
        cases = []
        cases.append(("no scalars", vtkImageData()))
        empty = vtkImageData()
        empty.SetDimensions(4, 4, 4)
        cases.append(("no point scalars", empty))
        multi = distance_image()
        arr = numpy_to_vtk(np.zeros(N * N * N, dtype=np.int64), deep=True)
        arr.SetName("wide")
        multi.GetPointData().SetScalars(arr)
        cases.append(("int64 scalars", multi))
        for what, data in cases:
            s.mapper.SetInputData(data)
            self.assertEqual(s.hits(), 0, what)
            self.assertEqual(len(s.errors), 1, what)
            s.mapper.SetInputData(good)
            self.assertGreater(s.hits(), 1000, what + ": the next valid input renders")
            self.assertEqual(s.errors, [])

    def test_no_isovalue_is_an_error(self):
        s = Scene()
        s.mapper.SetInputData(distance_image())
        s.mapper.SelectScalarArray("large")
        s.mapper.SetScalarModeToUsePointFieldData()
        self.assertGreater(s.hits(), 1000)
        s.renderer.GetVolumes().GetItemAsObject(0).GetProperty().GetIsoSurfaceValues().SetNumberOfContours(0)
        s.errors.clear()
        s.window.Render()
        self.assertEqual(len(s.errors), 1)


if __name__ == "__main__":
    unittest.main(argv=sys.argv[:1])
