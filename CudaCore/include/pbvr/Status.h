// Status codes: the core reports bad input with a status, never a crash.
#pragma once

namespace pbvr
{

enum class Status
{
  Ok,
  InvalidVolume,   ///< null data, a dimension < 1, non-positive or non-finite spacing
  InvalidViewport, ///< width or height < 1
  InvalidSettings, ///< a setting outside its documented range
  InvalidCamera,   ///< a singular or non-finite index -> clip matrix
  OutOfMemory,     ///< an allocation failed
  DeviceError      ///< a CUDA call failed (the CUDA renderer's lastError() has its message)
};

inline const char* statusMessage(Status s)
{
  switch (s)
  {
    case Status::Ok: return "ok";
    case Status::InvalidVolume: return "invalid volume: null data, a dimension below 1, or bad spacing";
    case Status::InvalidViewport: return "invalid viewport: width and height must be at least 1";
    case Status::InvalidSettings:
      return "invalid settings: need fullRefreshInterval >= 1, 0 < kappaMin <= kappaMax, brickSize >= 1, "
             "0 <= refinementIterations <= 30, normalOrder 2 or 4, silhouetteVoxels >= 0, a known refresh mode "
             "and predictor, 0 <= lightCount <= 8";
    case Status::InvalidCamera: return "invalid camera: the index-to-clip matrix is singular or not finite";
    case Status::OutOfMemory: return "out of memory";
    case Status::DeviceError: return "device error: a CUDA call failed";
  }
  return "unknown status";
}

} // namespace pbvr
