"""A newcomer's script that swaps the mapper class renders the right surface.

    TestPythonSwapFromGPUMapper.py DATA_DIR [TEMP_DIR]

`render_isosurface` is the script a VTK user writes for vtkGPUVolumeRayCastMapper with
the ISOSURFACE blend mode; it is run with pbvr's class swapped in (nothing else changes)
and compared with vtkFlyingEdges3D polygons of the same isovalue seen by the same camera:
the surface pixels (hit mask, told from a magenta background that a grey surface cannot
take) and, where both hit, the window depth turned into distance from the eye. Checked on
the still frame the user sees first, on a predicted frame after an interactive turn, and,
where this OpenGL renders it, against the GPU mapper itself. TEMP_DIR receives the images.
"""
import os
import sys

import numpy as np
from vtkmodules.util.numpy_support import vtk_to_numpy
from vtkmodules.vtkCommonCore import vtkFloatArray
from vtkmodules.vtkCommonDataModel import vtkPiecewiseFunction
from vtkmodules.vtkFiltersCore import vtkFlyingEdges3D
from vtkmodules.vtkIOImage import vtkPNGWriter
from vtkmodules.vtkIOXML import vtkXMLImageDataReader
from vtkmodules.vtkRenderingCore import (
    vtkActor,
    vtkColorTransferFunction,
    vtkPolyDataMapper,
    vtkRenderer,
    vtkRenderWindow,
    vtkRenderWindowInteractor,
    vtkVolume,
    vtkVolumeProperty,
    vtkWindowToImageFilter,
)
from vtkmodules.vtkRenderingVolume import vtkGPUVolumeRayCastMapper
import vtkmodules.vtkInteractionStyle  # noqa: F401
import vtkmodules.vtkRenderingOpenGL2  # noqa: F401
import vtkmodules.vtkRenderingVolumeOpenGL2  # noqa: F401  (the OpenGL GPU mapper)

import pbvr

SIZE = 300
BACKGROUND = (1.0, 0.0, 1.0)  # magenta: a grey surface (R = G = B) never has this colour
# Hit masks must agree as |pbvr ∩ reference| / |pbvr ∪ reference|. They differ along
# silhouettes, where a ray through the trilinear field and the triangles between edge
# crossings part by a fraction of a voxel.
MIN_AGREEMENT = 0.98
# Share of the pixels hit by both whose distances from the eye agree within a voxel, and
# the median difference (measured about 0.05 voxels; a shift of the data by half a voxel
# gives 0.5).
MIN_DEPTH_WITHIN_VOXEL = 0.98
MAX_MEDIAN_DEPTH_VOXELS = 0.15
# A predicted frame steps sparsely (1/kappa voxels) from the last frame's hits: it misses
# some features thinner than a step and, at some silhouettes, takes a surface behind the
# nearest one, until the next full frame. Bounds a little under what this build measures
# (masks 99.5% headsq, 95.7% bucky; depth within a voxel 97.4%, 95.1%).
TURN_DEGREES = 2.0
MIN_PREDICTED_AGREEMENT = 0.94
MIN_PREDICTED_DEPTH_WITHIN_VOXEL = 0.93
# The GPU mapper samples along the ray (no hit solve), so its silhouettes are rougher
# (measured: 99.5% headsq, 96.0% bucky).
MIN_GPU_AGREEMENT = 0.93

CASES = [
    # file, isovalue, camera (azimuth, elevation, view up) from a view along +y
    ("headsq/headsq.vti", 500.0, (30.0, 20.0, (0.0, 0.0, -1.0))),
    ("bucky/bucky.vti", 80.0, (30.0, 25.0, (0.0, 0.0, 1.0))),
]


def render_isosurface(file_name, isovalue, camera_setup, mapper_class):
    """The user's script: a shaded grey isosurface, as for vtkGPUVolumeRayCastMapper."""
    reader = vtkXMLImageDataReader()
    reader.SetFileName(file_name)

    colour = vtkColorTransferFunction()
    colour.AddRGBPoint(isovalue, 0.8, 0.8, 0.8)
    opacity = vtkPiecewiseFunction()
    opacity.AddPoint(isovalue - 1.0, 1.0)
    opacity.AddPoint(isovalue + 1.0, 1.0)
    volumeProperty = vtkVolumeProperty()
    volumeProperty.SetColor(colour)
    volumeProperty.SetScalarOpacity(opacity)
    volumeProperty.SetInterpolationTypeToLinear()
    volumeProperty.ShadeOn()
    volumeProperty.GetIsoSurfaceValues().SetValue(0, isovalue)

    mapper = mapper_class()
    mapper.SetInputConnection(reader.GetOutputPort())
    mapper.SetBlendModeToIsoSurface()
    volume = vtkVolume()
    volume.SetMapper(mapper)
    volume.SetProperty(volumeProperty)

    renderer = vtkRenderer()
    renderer.AddVolume(volume)
    renderer.SetBackground(*BACKGROUND)
    window = vtkRenderWindow()
    window.SetSize(SIZE, SIZE)
    window.SetMultiSamples(0)  # no blended silhouettes: every pixel is surface or background
    window.AddRenderer(renderer)
    interactor = vtkRenderWindowInteractor()
    interactor.SetRenderWindow(window)
    setup_camera(renderer, camera_setup)
    window.Render()
    # interactor.Start() would follow; the test looks at the first image instead.
    return window, renderer, mapper, interactor


def setup_camera(renderer, camera_setup):
    azimuth, elevation, view_up = camera_setup
    camera = renderer.GetActiveCamera()
    camera.SetFocalPoint(0.0, 0.0, 0.0)
    camera.SetPosition(0.0, -1.0, 0.0)
    camera.SetViewUp(*view_up)
    camera.Azimuth(azimuth)
    camera.Elevation(elevation)
    camera.OrthogonalizeViewUp()
    renderer.ResetCamera()
    renderer.ResetCameraClippingRange()


def grab(window, temp_dir, name):
    """What the last render drew (not re-rendered): hit mask and depth, rows bottom up."""
    w2i = vtkWindowToImageFilter()
    w2i.SetInput(window)
    w2i.ReadFrontBufferOff()
    w2i.ShouldRerenderOff()
    w2i.Update()
    if temp_dir:
        writer = vtkPNGWriter()
        writer.SetFileName(os.path.join(temp_dir, "TestPythonSwapFromGPUMapper-%s.png" % name))
        writer.SetInputConnection(w2i.GetOutputPort())
        writer.Write()
    rgb = vtk_to_numpy(w2i.GetOutput().GetPointData().GetScalars()).reshape(SIZE, SIZE, 3).astype(int)
    depth = vtkFloatArray()
    window.GetZbufferData(0, 0, SIZE - 1, SIZE - 1, depth)
    background = np.array([round(255 * c) for c in BACKGROUND])
    return np.any(rgb != background, axis=2), vtk_to_numpy(depth).reshape(SIZE, SIZE).copy()


def reference_image(window, renderer, file_name, isovalue, temp_dir, name):
    """vtkFlyingEdges3D polygons of the isovalue in place of `renderer`, same camera."""
    reader = vtkXMLImageDataReader()
    reader.SetFileName(file_name)
    contour = vtkFlyingEdges3D()
    contour.SetInputConnection(reader.GetOutputPort())
    contour.SetValue(0, isovalue)
    mapper = vtkPolyDataMapper()
    mapper.SetInputConnection(contour.GetOutputPort())
    mapper.ScalarVisibilityOff()
    actor = vtkActor()
    actor.SetMapper(mapper)
    actor.GetProperty().SetColor(0.8, 0.8, 0.8)
    reference = vtkRenderer()
    reference.AddActor(actor)
    reference.SetBackground(*BACKGROUND)
    reference.SetActiveCamera(renderer.GetActiveCamera())  # clipping range included
    window.RemoveRenderer(renderer)
    window.AddRenderer(reference)
    window.Render()
    image = grab(window, temp_dir, name)
    window.RemoveRenderer(reference)
    window.AddRenderer(renderer)
    return image


def eye_distance(z, camera):
    """Window depth (0..1) to distance from the eye along the view axis (perspective)."""
    near, far = camera.GetClippingRange()
    ndc = 2.0 * z.astype(np.float64) - 1.0
    return 2.0 * near * far / ((far + near) - ndc * (far - near))


def agreement(a, b):
    union = np.count_nonzero(a | b)
    return np.count_nonzero(a & b) / union if union else 1.0


def compare(label, hit, z, ref_hit, ref_z, camera, voxel, min_agreement, min_within, failures):
    agree = agreement(hit, ref_hit)
    print("%s: pbvr %d hit pixels, flying edges %d; %d differ (%.2f%% of the image); agreement "
          "|A∩B|/|A∪B| %.2f%% (need %.0f%%)" % (label, hit.sum(), ref_hit.sum(), np.count_nonzero(hit != ref_hit),
                                               100.0 * np.count_nonzero(hit != ref_hit) / hit.size, 100.0 * agree,
                                               100.0 * min_agreement))
    if ref_hit.sum() < 0.05 * ref_hit.size:
        failures.append("%s: the reference surface covers under 5%% of the image" % label)
    if agree < min_agreement:
        failures.append("%s: hit mask agreement %.2f%% < %.0f%%" % (label, 100 * agree, 100 * min_agreement))
    both = hit & ref_hit
    dz = np.abs(eye_distance(z, camera) - eye_distance(ref_z, camera))[both] / voxel
    within = np.count_nonzero(dz < 1.0) / max(1, dz.size)
    print("%s: depth |pbvr - flying edges| over %d pixels, in voxels: median %.3f (at most %.2f), 99th "
          "percentile %.3f; %.2f%% within a voxel (need %.0f%%)"
          % (label, dz.size, np.median(dz), MAX_MEDIAN_DEPTH_VOXELS, np.percentile(dz, 99), 100 * within,
             100 * min_within))
    if within < min_within:
        failures.append("%s: only %.2f%% of depths within a voxel" % (label, 100 * within))
    if not np.median(dz) <= MAX_MEDIAN_DEPTH_VOXELS:
        failures.append("%s: median depth difference %.3f voxels > %.2f"
                        % (label, np.median(dz), MAX_MEDIAN_DEPTH_VOXELS))


def check_case(data_dir, temp_dir, file_name, isovalue, camera_setup):
    path = os.path.join(data_dir, file_name)
    tag = os.path.splitext(os.path.basename(file_name))[0]
    failures = []

    window, renderer, mapper, interactor = render_isosurface(
        path, isovalue, camera_setup, pbvr.vtkPredictionBufferVolumeMapper)
    camera = renderer.GetActiveCamera()
    voxel = min(mapper.GetInput().GetSpacing())
    stats = mapper.GetLastFrameStatistics()

    # The first image: a still frame (an interactor at its still update rate).
    kind = stats.GetFrameKind()
    if not kind.startswith("full"):
        failures.append("%s: the first frame is '%s', not a full traversal" % (tag, kind))
    hit, z = grab(window, temp_dir, tag + "-pbvr")
    ref_hit, ref_z = reference_image(window, renderer, path, isovalue, temp_dir, tag + "-flyingedges")
    compare("%s iso %g, %s frame" % (tag, isovalue, kind), hit, z, ref_hit, ref_z, camera, voxel, MIN_AGREEMENT,
            MIN_DEPTH_WITHIN_VOXEL, failures)

    # A frame during interaction: the interactor raises the desired update rate, the camera
    # turns a little, and the mapper predicts from the previous frame.
    window.SetDesiredUpdateRate(interactor.GetDesiredUpdateRate())
    camera.Azimuth(TURN_DEGREES)
    window.Render()
    kind = stats.GetFrameKind()
    if kind != "predicted":
        failures.append("%s: the frame after a %g degree interactive turn is '%s', not predicted"
                        % (tag, TURN_DEGREES, kind))
    print("%s: predicted frame: %d local, %d sparse, %d full traversals" %
          (tag, stats.GetPixelsLocal(), stats.GetPixelsSparse(), stats.GetPixelsFull()))
    hit_p, z_p = grab(window, temp_dir, tag + "-pbvr-predicted")
    ref_hit_p, ref_z_p = reference_image(window, renderer, path, isovalue, None, None)
    compare("%s, %s frame after %g degrees" % (tag, kind, TURN_DEGREES), hit_p, z_p, ref_hit_p, ref_z_p, camera,
            voxel, MIN_PREDICTED_AGREEMENT, MIN_PREDICTED_DEPTH_WITHIN_VOXEL, failures)
    window.Finalize()

    # The same script with the class it was written for, where this OpenGL renders it.
    gpu_window, _, _, _ = render_isosurface(path, isovalue, camera_setup, vtkGPUVolumeRayCastMapper)
    gpu_hit, _ = grab(gpu_window, temp_dir, tag + "-gpu")
    gpu_window.Finalize()
    if gpu_hit.sum() == 0:
        print("%s: vtkGPUVolumeRayCastMapper drew nothing on this OpenGL; that comparison is skipped" % tag)
    else:
        gpu_agree = agreement(hit, gpu_hit)
        print("%s: vtkGPUVolumeRayCastMapper %d hit pixels; agreement with pbvr %.2f%% (need %.0f%%), with "
              "flying edges %.2f%%" % (tag, gpu_hit.sum(), 100 * gpu_agree, 100 * MIN_GPU_AGREEMENT,
                                       100 * agreement(ref_hit, gpu_hit)))
        if gpu_agree < MIN_GPU_AGREEMENT:
            failures.append("%s: pbvr and GPU mapper masks agree %.2f%% < %.0f%%"
                            % (tag, 100 * gpu_agree, 100 * MIN_GPU_AGREEMENT))
    return failures


def main():
    data_dir = sys.argv[1]
    temp_dir = sys.argv[2] if len(sys.argv) > 2 else None
    failures = []
    for file_name, isovalue, camera_setup in CASES:
        failures += check_case(data_dir, temp_dir, file_name, isovalue, camera_setup)
    for f in failures:
        print("FAILED:", f)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
