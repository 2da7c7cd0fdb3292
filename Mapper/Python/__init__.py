"""pbvr: the prediction-buffer isosurface volume mapper for VTK.

    import pbvr
    mapper = pbvr.vtkPredictionBufferVolumeMapper()

Use it where vtkGPUVolumeRayCastMapper with the ISOSURFACE blend mode would go.
"""
# The wrapped classes derive from ParaView's VTK classes: load those modules first so
# the base classes are registered when ours are.
from vtkmodules import vtkCommonCore, vtkCommonDataModel, vtkRenderingCore, vtkRenderingVolume  # noqa: F401

from .pbvrMapper import vtkPredictionBufferFrameStatistics, vtkPredictionBufferVolumeMapper

__all__ = ["vtkPredictionBufferVolumeMapper", "vtkPredictionBufferFrameStatistics"]
