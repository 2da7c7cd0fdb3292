"""pvbatch: the plugin loads, "Prediction Buffer Isosurface" is offered for image data, and
the Wavelet and a real CT volume (headsq, skin at 500) render like their baselines; a new
isovalue (bone, 1150) renders like its own baseline and unlike the first.

    pvbatch TestPVBatchIsosurface.py PLUGIN_DIR DATA_DIR BASELINE_DIR TEMP_DIR
"""
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from paraview import simple  # noqa: E402

import pbvr_pvtest as T  # noqa: E402
import pbvr_scene as S  # noqa: E402

plugin_dir, data_dir, baseline_dir, temp_dir = [os.path.abspath(a) for a in sys.argv[1:5]]
rendered_dir = os.path.join(temp_dir, "paraview-rendered")
os.makedirs(rendered_dir, exist_ok=True)
simple.LoadPlugin(T.plugin_library(plugin_dir), remote=False, ns=globals())
failures = []
background = [round(255 * c) for c in S.BACKGROUND]


def check(name, cond, detail=""):
    print("%s: %s %s" % ("ok" if cond else "FAIL", name, detail))
    if not cond:
        failures.append(name + " " + detail)


def shot(view, name):
    # Not in temp_dir itself: vtkTesting writes its copy of the test image there.
    png = S.save(view, os.path.join(rendered_dir, name))
    err = T.compare_with_baseline(png, baseline_dir, temp_dir)
    check("baseline " + name, err is None, err or "")
    img = T.read_png(png)
    fg = T.foreground_fraction(img, background)
    # A blank (or outline-only) view would match nothing of the surface baselines, but
    # say it plainly: the surface covers a good part of each of these views.
    check("surface covers the view " + name, fg > 0.05, "(%.1f %% of pixels)" % (100 * fg))
    return img


view = S.make_view()

wavelet = simple.Wavelet()
rep = S.show_isosurface(wavelet, view, "RTData", 150.0)
check("representation offered", S.REPRESENTATION in rep.GetProperty("Representation").Available,
      str(rep.GetProperty("Representation").Available))
check("representation selected", rep.Representation == S.REPRESENTATION, rep.Representation)
S.side_camera(view, wavelet.GetDataInformation().GetBounds(), azimuth=30, elevation=20)
shot(view, "PVBatchWavelet150.png")
simple.Hide(wavelet, view)

head = S.open_headsq(data_dir)
rep = S.show_isosurface(head, view, "CT", 500.0)
S.side_camera(view, head.GetDataInformation().GetBounds(), azimuth=30, elevation=10)
skin = shot(view, "PVBatchHeadsq500.png")
rep.Isovalue = 1150.0
bone = shot(view, "PVBatchHeadsq1150.png")
f = T.changed_fraction(skin, bone)
check("the new isovalue changes the picture", f > 0.05, "(%.1f %% of pixels)" % (100 * f))

# Views are released before the interpreter exits: a view still alive at exit is
# destroyed after the X connection is gone, and pvbatch then dies with SIGSEGV.
S.release(view)
if failures:
    print("FAILED:\n  " + "\n  ".join(failures))
    sys.exit(1)
print("all checks passed")
