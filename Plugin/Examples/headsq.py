"""Opens Data/headsq (CT head) as "Prediction Buffer Isosurface" at the skin (500).

In the GUI:  ./pbvr paraview --script=Plugin/Examples/headsq.py   (from the repository root)
In pvbatch:  ./pbvr pvbatch Plugin/Examples/headsq.py   (renders once)
"""
import os

from paraview import simple

root = os.environ.get("PBVR_ROOT", os.getcwd())
reader = simple.XMLImageDataReader(FileName=[os.path.join(root, "Data", "headsq", "headsq.vti")])
view = simple.GetActiveViewOrCreate("RenderView")
rep = simple.Show(reader, view)
rep.SetRepresentationType("Prediction Buffer Isosurface")
simple.ColorBy(rep, ("POINTS", "CT"))
rep.Isovalue = 500.0
rep.SurfaceColor = [0.93, 0.82, 0.72]

# Face on, head up (the data's z axis points down the body).
b = reader.GetDataInformation().GetBounds()
c = [(b[0] + b[1]) / 2, (b[2] + b[3]) / 2, (b[4] + b[5]) / 2]
view.CameraFocalPoint = c
view.CameraPosition = [c[0], c[1] - 1000.0, c[2]]
view.CameraViewUp = [0, 0, -1]
simple.ResetCamera(view)
view.GetActiveCamera().Azimuth(30)
simple.SetActiveSource(reader)
simple.Render(view)
