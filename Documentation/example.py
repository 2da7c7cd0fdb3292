#!/usr/bin/env python3
"""Render the isosurface of a .vti volume with pbvr while the camera turns.

    ./pbvr python Documentation/example.py                       # headsq, iso 500
    ./pbvr python Documentation/example.py Data/bucky/bucky.vti 80 --frames 36
    ./pbvr python Documentation/example.py --png head.png --exr head.exr
    ./pbvr python Documentation/example.py --interactive

The pipeline is the one a VTK user writes for vtkGPUVolumeRayCastMapper with the
ISOSURFACE blend mode; only the mapper class is pbvr's. Each frame prints the mapper's
statistics: the frame kind (full traversal or predicted), its time, and how many pixels
each traversal kind handled.
"""
import argparse
import os

from vtkmodules.vtkCommonDataModel import vtkPiecewiseFunction
from vtkmodules.vtkIOImage import vtkPNGWriter
from vtkmodules.vtkIOXML import vtkXMLImageDataReader
from vtkmodules.vtkRenderingCore import (
    vtkColorTransferFunction,
    vtkLight,
    vtkRenderer,
    vtkRenderWindow,
    vtkRenderWindowInteractor,
    vtkVolume,
    vtkVolumeProperty,
    vtkWindowToImageFilter,
)
import vtkmodules.vtkInteractionStyle  # noqa: F401  (the default trackball style)
import vtkmodules.vtkRenderingOpenGL2  # noqa: F401  (the OpenGL render window)

import pbvr

HERE = os.path.dirname(os.path.abspath(__file__))
DEFAULT_VOLUME = os.path.join(HERE, "..", "Data", "headsq", "headsq.vti")


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("volume", nargs="?", default=DEFAULT_VOLUME, help="a .vti file (default: headsq)")
    parser.add_argument("isovalue", nargs="?", type=float, default=500.0, help="default 500 (headsq skin)")
    parser.add_argument("--frames", type=int, default=20, help="frames of rotation (default 20)")
    parser.add_argument("--degrees", type=float, default=3.0, help="turn per frame (default 3)")
    parser.add_argument("--size", type=int, nargs=2, default=(400, 400), metavar=("W", "H"))
    parser.add_argument("--png", metavar="PATH", help="write the last frame as PNG")
    parser.add_argument("--exr", metavar="PATH", help="write the last frame as multi-channel EXR")
    parser.add_argument("--interactive", action="store_true", help="then rotate it yourself")
    args = parser.parse_args()

    reader = vtkXMLImageDataReader()
    reader.SetFileName(args.volume)
    reader.Update()
    lo, hi = reader.GetOutput().GetPointData().GetScalars().GetRange()

    # The surface colour is the colour transfer function at the isovalue.
    colour = vtkColorTransferFunction()
    colour.AddRGBPoint(lo, 0.35, 0.55, 0.9)
    colour.AddRGBPoint(args.isovalue, 0.95, 0.8, 0.65)
    colour.AddRGBPoint(hi, 1.0, 1.0, 1.0)
    opacity = vtkPiecewiseFunction()  # read by the GPU mapper; pbvr draws the surface opaque
    opacity.AddPoint(lo, 1.0)
    opacity.AddPoint(hi, 1.0)

    volumeProperty = vtkVolumeProperty()
    volumeProperty.SetColor(colour)
    volumeProperty.SetScalarOpacity(opacity)
    volumeProperty.SetInterpolationTypeToLinear()
    volumeProperty.ShadeOn()
    volumeProperty.SetAmbient(0.15)
    volumeProperty.SetDiffuse(0.8)
    volumeProperty.SetSpecular(0.3)
    volumeProperty.SetSpecularPower(30.0)
    volumeProperty.GetIsoSurfaceValues().SetValue(0, args.isovalue)

    # Where vtkGPUVolumeRayCastMapper() + SetBlendModeToIsoSurface() would go.
    mapper = pbvr.vtkPredictionBufferVolumeMapper()
    mapper.SetInputConnection(reader.GetOutputPort())
    mapper.SetBlendModeToIsoSurface()  # what pbvr always renders; kept so the line swaps back

    volume = vtkVolume()
    volume.SetMapper(mapper)
    volume.SetProperty(volumeProperty)

    renderer = vtkRenderer()
    renderer.AddVolume(volume)
    renderer.SetBackground(0.1, 0.1, 0.15)
    # A key light above and to the left of the camera, moving with it.
    light = vtkLight()
    light.SetLightTypeToCameraLight()
    light.SetPosition(-0.5, 0.7, 1.0)
    light.SetFocalPoint(0.0, 0.0, 0.0)
    renderer.AddLight(light)

    # Looking at the face of headsq (its z axis runs from the chin to the crown).
    camera = renderer.GetActiveCamera()
    camera.SetFocalPoint(0.0, 0.0, 0.0)
    camera.SetPosition(0.0, -1.0, 0.0)
    camera.SetViewUp(0.0, 0.0, -1.0)
    camera.Azimuth(30.0)
    camera.Elevation(20.0)
    renderer.ResetCamera()
    camera.Dolly(1.3)
    renderer.ResetCameraClippingRange()

    renWin = vtkRenderWindow()
    # One sample per pixel: the ray-cast image gains nothing from multisampling, which
    # costs llvmpipe 15-18 ms a 512^2 frame (Documentation/performance.md, fifth pass).
    renWin.SetMultiSamples(0)
    renWin.SetSize(*args.size)
    renWin.AddRenderer(renderer)
    interactor = vtkRenderWindowInteractor()
    interactor.SetRenderWindow(renWin)

    # A frame rendered at the interactor's still update rate is fully traversed (so are
    # screenshots, which render again). The scripted turn asks for the interactive rate,
    # as the interactor does while a mouse button is down, and the mapper predicts.
    still_rate = interactor.GetStillUpdateRate()
    renWin.SetDesiredUpdateRate(interactor.GetDesiredUpdateRate())
    print(f"{'frame':>5} {'kind':<26} {'ms':>7} {'full':>7} {'sparse':>7} {'local':>7} {'none':>7} {'hits':>7}")
    for i in range(args.frames + 1):
        if i == args.frames:
            renWin.SetDesiredUpdateRate(still_rate)  # the last frame: full quality
        elif i > 0:
            camera.Azimuth(args.degrees)
        renWin.Render()
        s = mapper.GetLastFrameStatistics()
        print(f"{s.GetFrameIndex():5d} {s.GetFrameKind():<26} {s.GetFrameTimeMs():7.1f} "
              f"{s.GetPixelsFull():7d} {s.GetPixelsSparse():7d} {s.GetPixelsLocal():7d} "
              f"{s.GetPixelsNone():7d} {s.GetHits():7d}")
    print(f"backend: {s.GetBackend()}, buffers: {s.GetBufferBytes() / 1e6:.1f} MB")

    if args.png:
        grab = vtkWindowToImageFilter()
        grab.SetInput(renWin)
        grab.ReadFrontBufferOff()
        grab.Update()
        writer = vtkPNGWriter()
        writer.SetFileName(args.png)
        writer.SetInputConnection(grab.GetOutputPort())
        writer.Write()
        print(f"wrote {args.png}")
    if args.exr:
        if not mapper.WriteFrameEXR(args.exr, renderer):
            raise SystemExit(f"could not write {args.exr}")
        print(f"wrote {args.exr} (channels R G B A Z T S)")

    if args.interactive:
        interactor.Initialize()
        interactor.Start()


if __name__ == "__main__":
    main()
