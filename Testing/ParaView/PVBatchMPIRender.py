"""Run by TestPVBatchMPI.py under pvbatch --symmetric, on 1 or 2 MPI ranks: renders
headsq (iso 500) seen edge on to the z planes and obliquely, and writes what the driver
compares: the images (rank 0) and, per rank, the extent of the piece its mapper drew (with
its ghost layers), the extent of the piece's own cells, and where the corners of the
latter project in each view.

    pvbatch --symmetric PVBatchMPIRender.py PLUGIN_DIR DATA_DIR OUT_PREFIX
"""
import json
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import numpy as np  # noqa: E402
from paraview import simple  # noqa: E402
from vtkmodules.util.numpy_support import vtk_to_numpy  # noqa: E402
from paraview.modules.vtkRemotingCore import vtkProcessModule  # noqa: E402

import pbvr  # noqa: E402,F401  (wraps the mapper class: GetInput)

import pbvr_pvtest as T  # noqa: E402
import pbvr_scene as S  # noqa: E402

plugin_dir, data_dir, prefix = sys.argv[1:4]
simple.LoadPlugin(T.plugin_library(os.path.abspath(plugin_dir)), remote=False, ns=globals())
rank = vtkProcessModule.GetProcessModule().GetPartitionId()



def non_ghost_extent(piece):
    """Point extent of the piece's cells that are not ghost cells."""
    ext = list(piece.GetExtent())
    ghosts = piece.GetCellGhostArray()
    if ghosts is None:
        return ext
    cd = [max(ext[2 * a + 1] - ext[2 * a], 1) for a in range(3)]
    own = (vtk_to_numpy(ghosts).reshape(cd[2], cd[1], cd[0]) & 1) == 0  # DUPLICATECELL
    kk, jj, ii = np.nonzero(own)
    return [ext[0] + int(ii.min()), ext[0] + int(ii.max()) + 1,
            ext[2] + int(jj.min()), ext[2] + int(jj.max()) + 1,
            ext[4] + int(kk.min()), ext[4] + int(kk.max()) + 1]


view = S.make_view()
head = S.open_headsq(data_dir)
rep = S.show_isosurface(head, view, "CT", 500.0)
bounds = head.GetDataInformation().GetBounds()
mapper = rep.GetClientSideObject().GetActiveRepresentation().GetActor().GetMapper()
renderer = view.GetRenderer()

record = {"rank": rank, "views": {}}
for name, az, el in (("side", 0.0, 0.0), ("oblique", 30.0, 10.0)):
    S.side_camera(view, bounds, azimuth=az, elevation=el)
    # Ranks other than 0 render their piece and take part in compositing; only rank 0's
    # file holds the composited image.
    S.save(view, "%s-%s%s.png" % (prefix, name, "" if rank == 0 else "-rank%d" % rank))
    piece = mapper.GetInput()
    ext = list(piece.GetExtent())
    owned = non_ghost_extent(piece)
    origin, spacing = piece.GetOrigin(), piece.GetSpacing()
    # Display coordinates (origin bottom left) of the 8 corners of the box of the
    # piece's own (non-ghost) cells.
    corners = []
    for k in (owned[4], owned[5]):
        for j in (owned[2], owned[3]):
            for i in (owned[0], owned[1]):
                p = [origin[0] + i * spacing[0], origin[1] + j * spacing[1], origin[2] + k * spacing[2]]
                renderer.SetWorldPoint(p[0], p[1], p[2], 1.0)
                renderer.WorldToDisplay()
                corners.append({"ijk": [i, j, k], "display": list(renderer.GetDisplayPoint())})
    record["extent"] = ext
    record["owned"] = owned
    record["views"][name] = corners
# Interactive renders on every rank: each piece keeps its own prediction buffer (rays that
# miss this piece's box are "missed box" there, whatever the other piece holds). Three
# 1-degree turns of the oblique view, the last one saved as rendered interactively.
stats = mapper.GetLastFrameStatistics()
view.UseInteractiveRenderingForScreenshots = 1
# ParaView renders interactive frames of a parallel view at half resolution by default:
# full resolution here, so the frames compare with one rank's (and the viewport, hence
# the prediction, stays the same from the still frame to the interactive ones).
view.ImageReductionFactor = 1
kinds = []
cam = view.GetActiveCamera()
for step in range(3):
    cam.Azimuth(1.0)
    if step < 2:
        view.InteractiveRender()
    else:
        S.save(view, "%s-interactive%s.png" % (prefix, "" if rank == 0 else "-rank%d" % rank))
    kinds.append(stats.GetFrameKind())
record["interactive_kinds"] = kinds
view.UseInteractiveRenderingForScreenshots = 0
with open("%s-rank%d.json" % (prefix, rank), "w") as f:
    json.dump(record, f)
S.release(view)
