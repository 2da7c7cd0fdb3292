"""Regression image of the bucky ball (C60 density, iso 80) through the Python wrapping.

    TestPythonRegressionImage.py -D DATA_DIR -B BASELINE_DIR -T TEMP_DIR

A missing baseline is written to TEMP_DIR and the test fails (vtk.test.Testing).
"""
import os

import numpy as np
from vtkmodules.test import Testing
from vtkmodules.util.numpy_support import vtk_to_numpy
from vtkmodules.vtkCommonDataModel import vtkPiecewiseFunction
from vtkmodules.vtkIOImage import vtkPNGReader
from vtkmodules.vtkIOXML import vtkXMLImageDataReader
from vtkmodules.vtkRenderingCore import (
    vtkColorTransferFunction,
    vtkRenderer,
    vtkRenderWindow,
    vtkRenderWindowInteractor,
    vtkVolume,
    vtkVolumeProperty,
    vtkWindowToImageFilter,
)
import vtkmodules.vtkInteractionStyle  # noqa: F401
import vtkmodules.vtkRenderingOpenGL2  # noqa: F401

import pbvr

# vtkImageDifference's thresholded error, the bound the C++ image tests use. That metric
# forgives shifts of a pixel or two and small colour changes (an isovalue of 84 instead of
# 80, or a 1 degree turn, still scores 0), so the rendered pixels are also compared one to
# one: the pbvr image is computed on the CPU, the same on any OpenGL. Measured: isovalue
# 84 changes 2.9% of pixels by more than 8 levels, a 1 degree turn 7.7%, specular 0.5
# for 0.3 2.0%; 4th-order normals 0.6%, exact intersection 0.8%.
THRESHOLD = 0.05
MAX_LEVELS = 8
MAX_CHANGED_FRACTION = 0.01


class TestPythonRegressionImage(Testing.vtkTest):
    def testBucky(self):
        reader = vtkXMLImageDataReader()
        reader.SetFileName(os.path.join(Testing.VTK_DATA_ROOT, "bucky", "bucky.vti"))

        colour = vtkColorTransferFunction()
        colour.AddRGBPoint(0.0, 0.2, 0.2, 0.8)
        colour.AddRGBPoint(80.0, 0.9, 0.7, 0.3)
        colour.AddRGBPoint(255.0, 1.0, 1.0, 1.0)
        opacity = vtkPiecewiseFunction()
        opacity.AddPoint(0.0, 1.0)
        opacity.AddPoint(255.0, 1.0)
        prop = vtkVolumeProperty()
        prop.SetColor(colour)
        prop.SetScalarOpacity(opacity)
        prop.SetInterpolationTypeToLinear()
        prop.ShadeOn()
        prop.SetSpecular(0.3)
        prop.SetSpecularPower(20.0)
        prop.GetIsoSurfaceValues().SetValue(0, 80.0)

        mapper = pbvr.vtkPredictionBufferVolumeMapper()
        mapper.SetInputConnection(reader.GetOutputPort())
        volume = vtkVolume()
        volume.SetMapper(mapper)
        volume.SetProperty(prop)

        renderer = vtkRenderer()
        renderer.AddVolume(volume)
        renderer.SetBackground(0.1, 0.1, 0.2)
        renWin = vtkRenderWindow()
        renWin.SetSize(300, 300)
        renWin.AddRenderer(renderer)
        # As in VTK's own tests: with an interactor at its still update rate every frame
        # is a still (fully traversed) one, including the one the comparison renders.
        interactor = vtkRenderWindowInteractor()
        interactor.SetRenderWindow(renWin)
        camera = renderer.GetActiveCamera()
        camera.Azimuth(30.0)
        camera.Elevation(25.0)
        renderer.ResetCamera()
        camera.Dolly(1.2)
        renderer.ResetCameraClippingRange()
        renWin.Render()

        stats = mapper.GetLastFrameStatistics()
        self.assertEqual(stats.GetFrameKind(), "full (no prediction)")
        self.assertGreater(stats.GetHits(), 0)
        baseline = Testing.getAbsImagePath("TestPythonRegressionImage.png")
        Testing.compareImage(renWin, baseline, threshold=THRESHOLD)  # renders once more
        self.assertEqual(stats.GetFrameKind(), "full (still camera)")
        self.assertEqual(stats.GetFrameIndex(), 1)

        # The same image, pixel by pixel (read back without rendering again).
        grab = vtkWindowToImageFilter()
        grab.SetInput(renWin)
        grab.ReadFrontBufferOff()
        grab.ShouldRerenderOff()
        grab.Update()
        png = vtkPNGReader()
        png.SetFileName(baseline)
        png.Update()
        rendered = vtk_to_numpy(grab.GetOutput().GetPointData().GetScalars())[:, :3].astype(int)
        expected = vtk_to_numpy(png.GetOutput().GetPointData().GetScalars())[:, :3].astype(int)
        self.assertEqual(rendered.shape, expected.shape)
        changed = np.mean(np.abs(rendered - expected).max(axis=1) > MAX_LEVELS)
        print("pixels changed by more than %d levels: %.3f%% (at most %.1f%%)"
              % (MAX_LEVELS, 100 * changed, 100 * MAX_CHANGED_FRACTION))
        self.assertLessEqual(changed, MAX_CHANGED_FRACTION)


if __name__ == "__main__":
    Testing.main([(TestPythonRegressionImage, "test")])
