"""The scenes of the ParaView tests, built with paraview.simple (pvbatch, pvpython client,
MPI ranks alike): image data shown as "Prediction Buffer Isosurface" in a fixed view."""
import os

from paraview import simple

from pbvr_pvtest import REPRESENTATION

BACKGROUND = (0.1, 0.1, 0.15)
VIEW_SIZE = (400, 400)


def make_view():
    view = simple.CreateView("RenderView")
    view.ViewSize = list(VIEW_SIZE)
    view.OrientationAxesVisibility = 0
    if hasattr(view, "UseColorPaletteForBackground"):
        view.UseColorPaletteForBackground = 0
    view.Background = list(BACKGROUND)
    # FXAA smooths the composited image of IceT (2 ranks, pvserver) but not pvbatch's
    # single-process image: off, so that the pictures of every mode can be compared.
    view.UseFXAA = 0
    simple.SetActiveView(view)
    return view


def show_isosurface(source, view, array, iso):
    rep = simple.Show(source, view)
    rep.SetRepresentationType(REPRESENTATION)
    simple.ColorBy(rep, ("POINTS", array))
    rep.Isovalue = iso
    return rep


def side_camera(view, bounds, azimuth=0.0, elevation=0.0):
    """Looks along +y at the centre of `bounds` with -z up (headsq's head up), then turns by azimuth and
    elevation (degrees). With no turn, z = const planes are seen edge on: a piece
    boundary across z projects to one image row."""
    c = [(bounds[0] + bounds[1]) / 2, (bounds[2] + bounds[3]) / 2, (bounds[4] + bounds[5]) / 2]
    view.CameraFocalPoint = c
    view.CameraPosition = [c[0], c[1] - 1000.0, c[2]]
    view.CameraViewUp = [0, 0, -1]
    view.CameraParallelProjection = 0
    simple.ResetCamera(view)
    cam = view.GetActiveCamera()
    if azimuth:
        cam.Azimuth(azimuth)
    if elevation:
        cam.Elevation(elevation)
        cam.OrthogonalizeViewUp()
    view.CameraPosition = cam.GetPosition()
    view.CameraFocalPoint = cam.GetFocalPoint()
    view.CameraViewUp = cam.GetViewUp()
    view.CenterOfRotation = c


def open_headsq(data_dir):
    path = os.path.join(data_dir, "headsq", "headsq.vti")
    return simple.XMLImageDataReader(FileName=[path])


def save(view, path):
    simple.SaveScreenshot(path, view, ImageResolution=list(VIEW_SIZE))
    return path


def release(view):
    """Deletes the view's representations, the view and the sources (see the tests' ends)."""
    for src in list(simple.GetSources().values()):
        simple.Delete(src)
    simple.Delete(view)
