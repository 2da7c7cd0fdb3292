"""pvbatch (builtin session): every plugin property reaches the mapper, the colouring
array choice selects the rendered array, and ParaView's
still/interactive render distinction reaches it too (still: full traversal;
interactive after a small turn: predicted frame).

    pvbatch TestPVProperties.py PLUGIN_DIR
"""
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from paraview import simple  # noqa: E402

import pbvr  # noqa: E402,F401  (wraps the mapper class for the client-side object)
import pbvr_pvtest as T  # noqa: E402
import pbvr_scene as S  # noqa: E402

simple.LoadPlugin(T.plugin_library(os.path.abspath(sys.argv[1])), remote=False, ns=globals())
failures = []


def colour_at(tf, x):
    rgb = [0.0, 0.0, 0.0]
    tf.GetColor(x, rgb)
    return rgb


def check(name, cond, detail=""):
    print("%s: %s %s" % ("ok" if cond else "FAIL", name, detail))
    if not cond:
        failures.append(name + " " + detail)


view = S.make_view()
wavelet = simple.Wavelet()
# Two point arrays: RTData and twice it, for the array selection below.
data = simple.Calculator(Input=wavelet, ResultArrayName="twice", Function="2*RTData")
rep = S.show_isosurface(data, view, "RTData", 150.0)
S.side_camera(view, wavelet.GetDataInformation().GetBounds(), azimuth=30, elevation=20)
simple.Render(view)

# The composite representation's active subproxy is the plugin's representation; its
# volume is drawn by the mapper.
composite = rep.GetClientSideObject()
active = composite.GetActiveRepresentation()
check("active representation", active.GetClassName() == "vtkPredictionBufferIsosurfaceRepresentation",
      active.GetClassName())
mapper = active.GetActor().GetMapper()
check("mapper class", mapper.GetClassName() == "vtkPredictionBufferVolumeMapper", mapper.GetClassName())

# Each property gets a value other than its default; the mapper must report it back.
cases = [
    ("PredictionEnabled", 0, mapper.GetPredictionEnabled),
    ("FullRefreshInterval", 7, mapper.GetFullRefreshInterval),
    ("RefreshMode", 0, mapper.GetRefreshMode),
    ("CertifyLocal", 0, mapper.GetCertifyLocal),
    ("RetraverseLostHits", 0, mapper.GetRetraverseLostHits),
    ("SearchNeighbourDepths", 0, mapper.GetSearchNeighbourDepths),
    ("KeepMisses", 0, mapper.GetKeepMisses),
    ("Predictor", 1, mapper.GetPredictor),
    ("SilhouetteThreshold", 3.5, mapper.GetSilhouetteThreshold),
    ("KappaMin", 0.15, mapper.GetKappaMin),
    ("KappaMax", 0.45, mapper.GetKappaMax),
    ("BrickSize", 16, mapper.GetBrickSize),
    ("RefinementIterations", 9, mapper.GetRefinementIterations),
    ("NormalOrder", 4, mapper.GetNormalOrder),
    ("IntersectionMode", 0, mapper.GetIntersectionMode),
    ("Backend", 1, mapper.GetBackend),
]
for name, value, getter in cases:
    before = getter()
    check("%s default differs from the test value" % name, before != value, "(%r)" % before)
    rep.SetPropertyWithName(name, value)
    simple.Render(view)
    got = getter()
    check("%s reaches the mapper" % name, abs(float(got) - float(value)) < 1e-12, "(set %r, mapper %r)" % (value, got))

# Isovalue and surface colour reach the volume property the mapper reads.
prop = active.GetActor().GetProperty()
rep.Isovalue = 171.5
rep.SurfaceColor = [0.2, 0.6, 0.4]
simple.Render(view)
iso = prop.GetIsoSurfaceValues()
check("Isovalue reaches the mapper's property",
      iso.GetNumberOfContours() == 1 and abs(iso.GetValue(0) - 171.5) < 1e-12,
      "(%d contours, first %r)" % (iso.GetNumberOfContours(), iso.GetValue(0) if iso.GetNumberOfContours() else None))
rgb = colour_at(prop.GetRGBTransferFunction(0), 171.5)
check("SurfaceColor is the surface's colour", max(abs(a - b) for a, b in zip(rgb, (0.2, 0.6, 0.4))) < 1e-6, str(rgb))
rep.MapIsovalueColor = 1
simple.Render(view)
lut = simple.GetColorTransferFunction("RTData").GetClientSideObject()
rgb = colour_at(prop.GetRGBTransferFunction(0), 171.5)
want = colour_at(lut, 171.5)
check("MapIsovalueColor: the colour map's colour at the isovalue",
      max(abs(a - b) for a, b in zip(rgb, want)) < 1e-6, "(%s vs %s)" % (rgb, want))
check("shading on by default", prop.GetShade(0) == 1, str(prop.GetShade(0)))

# The array is the one chosen for colouring: the mapper selects it by name.
check("array selection: RTData", mapper.GetArrayName() == "RTData", str(mapper.GetArrayName()))
hits_rtdata = mapper.GetLastFrameStatistics().GetHits()
simple.ColorBy(rep, ("POINTS", "twice"))
simple.Render(view)
check("array selection: twice", mapper.GetArrayName() == "twice", str(mapper.GetArrayName()))
# The same isovalue on twice the field is the surface RTData = 85.75: another picture.
hits_twice = mapper.GetLastFrameStatistics().GetHits()
check("the selected array is the one rendered", hits_twice != hits_rtdata,
      "(hits %d with RTData, %d with twice)" % (hits_rtdata, hits_twice))
simple.ColorBy(rep, ("POINTS", "RTData"))

# Still vs interactive: ParaView's StillRender is fully traversed, its InteractiveRender
# after a small turn uses the prediction.
rep.PredictionEnabled = 1
rep.FullRefreshInterval = 10
stats = mapper.GetLastFrameStatistics()
simple.Render(view)  # still
kinds = []
cam = view.GetActiveCamera()
for i in range(4):
    cam.Azimuth(1.0)
    view.InteractiveRender()
    kinds.append((stats.GetFrameKind(), bool(stats.GetPredicted())))
print("interactive frames:", kinds)
check("interactive renders use the prediction", sum(p for _, p in kinds) >= 3, str(kinds))
cam.Azimuth(1.0)
view.StillRender()
check("a still render after a turn is fully traversed",
      not stats.GetPredicted() and "still" in stats.GetFrameKind(), stats.GetFrameKind())

S.release(view)
if failures:
    print("FAILED:\n  " + "\n  ".join(failures))
    sys.exit(1)
print("all checks passed")
