#include "vtkPredictionBufferFrameStatistics.h"

#include "vtkObjectFactory.h"

vtkStandardNewMacro(vtkPredictionBufferFrameStatistics);

void vtkPredictionBufferFrameStatistics::SetValues(vtkTypeInt64 none, vtkTypeInt64 full, vtkTypeInt64 sparse,
  vtkTypeInt64 local, vtkTypeInt64 hits, vtkTypeInt64 samples, vtkTypeInt64 cells, vtkTypeInt64 bricksSkipped,
  double frameMs, double traversalMs, double brickMs, vtkTypeInt64 bytes, vtkTypeInt64 frameIndex, bool predicted,
  const char* kind, const char* reason, const char* backend)
{
  this->PixelsNone = none;
  this->PixelsFull = full;
  this->PixelsSparse = sparse;
  this->PixelsLocal = local;
  this->Hits = hits;
  this->Samples = samples;
  this->Cells = cells;
  this->BricksSkipped = bricksSkipped;
  this->FrameTimeMs = frameMs;
  this->TraversalTimeMs = traversalMs;
  this->BrickBuildMs = brickMs;
  this->BufferBytes = bytes;
  this->FrameIndex = frameIndex;
  this->Predicted = predicted;
  this->FrameKind = kind;
  this->InvalidationReason = reason;
  this->Backend = backend;
  this->Modified();
}

void vtkPredictionBufferFrameStatistics::SetBackendReason(const char* reason)
{
  this->BackendReason = reason ? reason : "none";
  this->Modified();
}

void vtkPredictionBufferFrameStatistics::SetPredictionDetails(
  vtkTypeInt64 keptMiss, int motionRadius, bool reprojected)
{
  this->PixelsKeptMiss = keptMiss;
  this->MotionRadius = motionRadius;
  this->Reprojected = reprojected;
  this->Modified();
}

void vtkPredictionBufferFrameStatistics::SetOpaqueDepth(bool read, bool used)
{
  this->OpaqueDepthRead = read;
  this->OpaqueDepthUsed = used;
  this->Modified();
}

void vtkPredictionBufferFrameStatistics::SetSampleDistance(int distance)
{
  this->SampleDistance = distance;
  this->Modified();
}

void vtkPredictionBufferFrameStatistics::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
  os << indent << "FrameKind: " << this->FrameKind << "\n";
  os << indent << "InvalidationReason: " << this->InvalidationReason << "\n";
  os << indent << "Backend: " << this->Backend << " (" << this->BackendReason << ")\n";
  os << indent << "Pixels (none/full/sparse/local): " << this->PixelsNone << " / " << this->PixelsFull << " / "
     << this->PixelsSparse << " / " << this->PixelsLocal << "\n";
  os << indent << "PixelsKeptMiss: " << this->PixelsKeptMiss << "\n";
  os << indent << "MotionRadius: " << this->MotionRadius << "\n";
  os << indent << "Reprojected: " << this->Reprojected << "\n";
  os << indent << "OpaqueDepth (read, used): " << this->OpaqueDepthRead << ", " << this->OpaqueDepthUsed << "\n";
  os << indent << "SampleDistance: " << this->SampleDistance << "\n";
  os << indent << "Hits: " << this->Hits << "\n";
  os << indent << "Samples: " << this->Samples << "\n";
  os << indent << "Cells: " << this->Cells << "\n";
  os << indent << "BricksSkipped: " << this->BricksSkipped << "\n";
  os << indent << "FrameTimeMs: " << this->FrameTimeMs << "\n";
  os << indent << "TraversalTimeMs: " << this->TraversalTimeMs << "\n";
  os << indent << "BrickBuildMs: " << this->BrickBuildMs << "\n";
  os << indent << "BufferBytes: " << this->BufferBytes << "\n";
  os << indent << "FrameIndex: " << this->FrameIndex << "\n";
}
