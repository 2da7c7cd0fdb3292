#include "vtkPredictionBufferVolumeMapper.h"

#include "vtkPredictionBufferFrameStatistics.h"

#include "vtkCamera.h"
#include "vtkColorTransferFunction.h"
#include "vtkContourValues.h"
#include "vtkDataArray.h"
#include "vtkDataSetAttributes.h"
#include "vtkImageData.h"
#include "vtkLight.h"
#include "vtkLightCollection.h"
#include "vtkLogger.h"
#include "vtkMatrix4x4.h"
#include "vtkObjectFactory.h"
#include "vtkOpenGLQuadHelper.h"
#include "vtkOpenGLRenderUtilities.h"
#include "vtkOpenGLRenderWindow.h"
#include "vtkOpenGLShaderCache.h"
#include "vtkOpenGLState.h"
#include "vtkPiecewiseFunction.h"
#include "vtkPointData.h"
#include "vtkPropCollection.h"
#include "vtkRenderWindowInteractor.h"
#include "vtkRenderer.h"
#include "vtkRendererCollection.h"
#include "vtkShaderProgram.h"
#include "vtkSmartPointer.h"
#include "vtkTextureObject.h"
#include "vtkUnsignedCharArray.h"
#include "vtkVolume.h"
#include "vtkVolumeProperty.h"
#include "vtk_glew.h"

#include "pbvr/CudaRenderer.h"
#include "pbvr/Renderer.h"

#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfOutputFile.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

vtkStandardNewMacro(vtkPredictionBufferVolumeMapper);

namespace
{

// VTK matrices are row-major (element(row, col)); GLM is column-major.
glm::dmat4 toGlm(const vtkMatrix4x4* m)
{
  glm::dmat4 g;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c)
      g[c][r] = m->GetElement(r, c);
  return g;
}

bool scalarTypeOf(int vtkType, pbvr::ScalarType& out)
{
  switch (vtkType)
  {
    case VTK_SIGNED_CHAR: out = pbvr::ScalarType::Int8; return true;
#if VTK_TYPE_CHAR_IS_SIGNED
    case VTK_CHAR: out = pbvr::ScalarType::Int8; return true;
#else
    case VTK_CHAR: out = pbvr::ScalarType::UInt8; return true;
#endif
    case VTK_UNSIGNED_CHAR: out = pbvr::ScalarType::UInt8; return true;
    case VTK_SHORT: out = pbvr::ScalarType::Int16; return true;
    case VTK_UNSIGNED_SHORT: out = pbvr::ScalarType::UInt16; return true;
    case VTK_INT: out = pbvr::ScalarType::Int32; return true;
    case VTK_UNSIGNED_INT: out = pbvr::ScalarType::UInt32; return true;
    case VTK_FLOAT: out = pbvr::ScalarType::Float32; return true;
    case VTK_DOUBLE: out = pbvr::ScalarType::Float64; return true;
    default: return false;
  }
}

// The paper's figures: depth in grey (near is light) and the flags in colour.
void colourPrediction(const float* d, int n, unsigned char* rgb)
{
  float tMin = pbvr::kFar, tMax = 0.0f;
  for (int i = 0; i < n; ++i)
    if (d[i] >= 0.0f)
    {
      tMin = std::min(tMin, d[i]);
      tMax = std::max(tMax, d[i]);
    }
  const float range = tMax > tMin ? tMax - tMin : 1.0f;
  for (int i = 0; i < n; ++i)
  {
    unsigned char* p = rgb + 3 * i;
    switch (pbvr::predictionState(d[i]))
    {
      case pbvr::PredictionState::Hit:
      {
        const auto g = static_cast<unsigned char>(230.0f - 180.0f * (d[i] - tMin) / range);
        p[0] = p[1] = p[2] = g;
        break;
      }
      case pbvr::PredictionState::HitBoxMissSurface: p[0] = 40; p[1] = 70; p[2] = 170; break;
      case pbvr::PredictionState::MissBox: p[0] = p[1] = p[2] = 0; break;
      case pbvr::PredictionState::NoInfo: p[0] = 200; p[1] = 30; p[2] = 30; break;
    }
  }
}

} // namespace

namespace
{
// The region of a piece outside its ghost cells, in the piece's index space (points
// counted from its extent minimum): [lo, hi] per axis. A parallel pipeline asked for
// ghost levels adds the neighbouring pieces' boundary cells as layers of duplicate cells
// at the piece's faces; the layers are walked from the centre cell (a few hundred
// lookups, not one per cell). False when there are no ghost cells, or when the centre
// cell is one (not that layout: everything is drawn).
bool nonGhostRegion(vtkImageData* input, glm::vec3& lo, glm::vec3& hi)
{
  vtkUnsignedCharArray* ghosts = input->GetCellGhostArray();
  if (!ghosts || !input->HasAnyGhostCells())
    return false;
  const int* dims = input->GetDimensions();
  const int cd[3] = { std::max(dims[0] - 1, 1), std::max(dims[1] - 1, 1), std::max(dims[2] - 1, 1) };
  if (ghosts->GetNumberOfTuples() < vtkIdType(cd[0]) * cd[1] * cd[2])
    return false;
  auto isGhost = [&](const int c[3]) {
    return (ghosts->GetValue(c[0] + vtkIdType(cd[0]) * (c[1] + vtkIdType(cd[1]) * c[2])) &
             vtkDataSetAttributes::DUPLICATECELL) != 0;
  };
  const int centre[3] = { cd[0] / 2, cd[1] / 2, cd[2] / 2 };
  if (isGhost(centre))
    return false;
  for (int a = 0; a < 3; ++a)
  {
    int c[3] = { centre[0], centre[1], centre[2] };
    int first = centre[a], last = centre[a];
    for (c[a] = first - 1; c[a] >= 0 && !isGhost(c); --c[a])
      first = c[a];
    for (c[a] = last + 1; c[a] < cd[a] && !isGhost(c); ++c[a])
      last = c[a];
    lo[a] = float(first);
    hi[a] = float(last + 1);
  }
  return true;
}

// Whether the depth buffer may hold opaque geometry when `ren` draws its volumes: a
// visible prop other than a volume in `ren`, or in another renderer of its layer or of a
// lower one, which may have drawn before it (volumes write no depth, except this
// mapper's own, which the display's depth test composites).
bool mayHoldOpaqueGeometry(vtkRenderWindow* win, vtkRenderer* ren)
{
  vtkRendererCollection* renderers = win->GetRenderers();
  vtkCollectionSimpleIterator rit;
  renderers->InitTraversal(rit);
  while (vtkRenderer* other = renderers->GetNextRenderer(rit))
  {
    if (other != ren && other->GetLayer() > ren->GetLayer())
      continue;
    vtkPropCollection* props = other->GetViewProps();
    vtkCollectionSimpleIterator pit;
    props->InitTraversal(pit);
    while (vtkProp* prop = props->GetNextProp(pit))
      if (prop->GetVisibility() && !vtkVolume::SafeDownCast(prop))
        return true;
  }
  return false;
}
} // namespace

struct vtkPredictionBufferVolumeMapper::Internals
{
  // What one view (renderer) keeps between frames.
  struct ViewState
  {
    pbvr::View view;
    std::vector<float> opaqueDepth;
    vtkSmartPointer<vtkTextureObject> colour, depth;
    std::unique_ptr<vtkOpenGLQuadHelper> quad;
    int width = 0, height = 0;
    // AutoAdjustPreviewSampleDistance: the last preview's cost, and the last full frame's
    // (every ray traversed in full: dearer than a preview), which the first preview goes by.
    pbvr::PreviewCost lastPreview, lastFullFrame;
    // Single-sample depth buffer that a multisampled framebuffer's depth is resolved into.
    GLuint resolveFramebuffer = 0, resolveDepth = 0;
    GLint resolveFormat = 0, resolveWidth = 0, resolveHeight = 0;
  };

  pbvr::CpuRenderer cpu;
  // The CUDA backend, created the first time a frame may use it; cudaWhy says why not
  // (or names the device).
  std::unique_ptr<pbvr::CudaRenderer> cuda;
  bool cudaProbed = false;
  std::string cudaWhy;
  pbvr::VolumeBricks bricks;
  pbvr::VolumeDesc lastVolume; ///< the last rendered frame's scalars (MeasureSampleCost)
  // The array lastVolume points into, held so that it outlives a change of input; its
  // pointer is checked again before use, as the array may have been reallocated since.
  vtkSmartPointer<vtkDataArray> lastScalars;
  int lastComponent = 0;
  std::map<vtkRenderer*, ViewState> views;
  vtkRenderer* lastRenderer = nullptr;
  vtkNew<vtkPredictionBufferFrameStatistics> stats;
  vtkNew<vtkImageData> predictionImage;

  ViewState* find(vtkRenderer* ren)
  {
    auto it = this->views.find(ren ? ren : this->lastRenderer);
    return it == this->views.end() ? nullptr : &it->second;
  }

  // Reads the depth of [x0, x0 + w) x [y0, y0 + h) of the framebuffer being drawn into.
  // vtkRenderWindow::GetZbufferData cannot be used: it reads the last finished frame. A
  // multisampled framebuffer cannot be read directly: its depth is first resolved (blit)
  // into a single-sample buffer of the same format.
  bool readOpaqueDepth(vtkOpenGLRenderWindow* win, ViewState& vs, int x0, int y0, int w, int h)
  {
    vtkOpenGLState* state = win->GetState();
    while (glGetError() != GL_NO_ERROR)
    {
      // Flags left by earlier GL calls would be taken for ours.
    }
    GLint draw = 0, samples = 0;
    glGetIntegerv(GL_DRAW_FRAMEBUFFER_BINDING, &draw);
    glGetIntegerv(GL_SAMPLES, &samples);
    state->PushFramebufferBindings();
    GLuint source = GLuint(draw);
    if (samples > 1)
    {
      GLint type = 0, name = 0, format = 0;
      glGetFramebufferAttachmentParameteriv(
        GL_DRAW_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_FRAMEBUFFER_ATTACHMENT_OBJECT_TYPE, &type);
      glGetFramebufferAttachmentParameteriv(
        GL_DRAW_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_FRAMEBUFFER_ATTACHMENT_OBJECT_NAME, &name);
      if (type == GL_RENDERBUFFER)
      {
        GLint previous = 0;
        glGetIntegerv(GL_RENDERBUFFER_BINDING, &previous);
        glBindRenderbuffer(GL_RENDERBUFFER, GLuint(name));
        glGetRenderbufferParameteriv(GL_RENDERBUFFER, GL_RENDERBUFFER_INTERNAL_FORMAT, &format);
        glBindRenderbuffer(GL_RENDERBUFFER, GLuint(previous));
      }
      else if (type == GL_TEXTURE)
      {
        GLint previous = 0;
        glGetIntegerv(GL_TEXTURE_BINDING_2D_MULTISAMPLE, &previous);
        glBindTexture(GL_TEXTURE_2D_MULTISAMPLE, GLuint(name));
        glGetTexLevelParameteriv(GL_TEXTURE_2D_MULTISAMPLE, 0, GL_TEXTURE_INTERNAL_FORMAT, &format);
        glBindTexture(GL_TEXTURE_2D_MULTISAMPLE, GLuint(previous));
      }
      if (format == 0)
      {
        state->PopFramebufferBindings();
        return false;
      }
      // A resolving blit needs equal rectangles: the buffer spans the window up to the viewport.
      const GLint W = x0 + w, H = y0 + h;
      if (!vs.resolveFramebuffer || vs.resolveFormat != format || vs.resolveWidth != W || vs.resolveHeight != H)
      {
        if (!vs.resolveFramebuffer)
        {
          glGenFramebuffers(1, &vs.resolveFramebuffer);
          glGenRenderbuffers(1, &vs.resolveDepth);
        }
        GLint previous = 0;
        glGetIntegerv(GL_RENDERBUFFER_BINDING, &previous);
        glBindRenderbuffer(GL_RENDERBUFFER, vs.resolveDepth);
        glRenderbufferStorage(GL_RENDERBUFFER, GLenum(format), W, H);
        glBindRenderbuffer(GL_RENDERBUFFER, GLuint(previous));
        state->vtkglBindFramebuffer(GL_DRAW_FRAMEBUFFER, vs.resolveFramebuffer);
        glFramebufferRenderbuffer(GL_DRAW_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, vs.resolveDepth);
        vs.resolveFormat = format;
        vs.resolveWidth = W;
        vs.resolveHeight = H;
      }
      state->vtkglBindFramebuffer(GL_READ_FRAMEBUFFER, GLuint(draw));
      state->vtkglBindFramebuffer(GL_DRAW_FRAMEBUFFER, vs.resolveFramebuffer);
      state->vtkglBlitFramebuffer(x0, y0, W, H, x0, y0, W, H, GL_DEPTH_BUFFER_BIT, GL_NEAREST);
      source = vs.resolveFramebuffer;
    }
    state->vtkglBindFramebuffer(GL_READ_FRAMEBUFFER, source);
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    glReadPixels(x0, y0, w, h, GL_DEPTH_COMPONENT, GL_FLOAT, vs.opaqueDepth.data());
    state->PopFramebufferBindings();
    return glGetError() == GL_NO_ERROR;
  }

  void releaseGL(vtkWindow* w)
  {
    if (auto* gl = vtkOpenGLRenderWindow::SafeDownCast(w))
      gl->MakeCurrent();
    for (auto& kv : this->views)
    {
      ViewState& v = kv.second;
      if (v.resolveFramebuffer)
      {
        glDeleteFramebuffers(1, &v.resolveFramebuffer);
        glDeleteRenderbuffers(1, &v.resolveDepth);
        v.resolveFramebuffer = v.resolveDepth = 0;
        v.resolveFormat = 0;
      }
      if (v.colour)
        v.colour->ReleaseGraphicsResources(w);
      if (v.depth)
        v.depth->ReleaseGraphicsResources(w);
      if (v.quad)
        v.quad->ReleaseGraphicsResources(w);
      v.quad.reset();
    }
  }
};

vtkPredictionBufferVolumeMapper::vtkPredictionBufferVolumeMapper()
  : Impl(new Internals)
{
}

vtkPredictionBufferVolumeMapper::~vtkPredictionBufferVolumeMapper() = default;

void vtkPredictionBufferVolumeMapper::SetNormalOrder(int order)
{
  if (order != 2 && order != 4)
  {
    vtkErrorMacro("NormalOrder must be 2 or 4, not " << order << "; keeping " << this->NormalOrder);
    return;
  }
  if (order != this->NormalOrder)
  {
    this->NormalOrder = order;
    this->Modified();
  }
}

vtkPredictionBufferFrameStatistics* vtkPredictionBufferVolumeMapper::GetLastFrameStatistics()
{
  return this->Impl->stats;
}

void vtkPredictionBufferVolumeMapper::InvalidatePrediction()
{
  for (auto& kv : this->Impl->views)
    kv.second.view.prediction.invalidate();
}

void vtkPredictionBufferVolumeMapper::SetCudaBlockSize(int x, int y)
{
  x = std::min(std::max(x, 1), 32);
  y = std::min(std::max(y, 1), 32);
  if (x != this->CudaBlockSize[0] || y != this->CudaBlockSize[1])
  {
    this->CudaBlockSize[0] = x;
    this->CudaBlockSize[1] = y;
    this->Modified();
  }
}

double vtkPredictionBufferVolumeMapper::MeasureSampleCost(int hits)
{
  const Internals& in = *this->Impl;
  if (!in.lastVolume.data || !in.lastScalars ||
    in.lastScalars->GetVoidPointer(in.lastComponent) != in.lastVolume.data ||
    in.lastScalars->GetNumberOfTuples() < in.lastVolume.voxelCount())
  {
    vtkErrorMacro("MeasureSampleCost needs a rendered frame whose scalars are still in place (it samples the "
                  "last frame's volume); render again first.");
    return -1.0;
  }
  return pbvr::sampleCostNs(in.lastVolume, std::max(1, hits));
}

int vtkPredictionBufferVolumeMapper::GetMinimumSamplesPerHit()
{
  pbvr::TraversalSettings s;
  s.refinementIterations = this->RefinementIterations;
  s.normalOrder = this->NormalOrder;
  return pbvr::minimumHitSamples(s);
}

bool vtkPredictionBufferVolumeMapper::IsCUDAAvailable()
{
  return pbvr::cudaDeviceAvailable();
}

void vtkPredictionBufferVolumeMapper::ReleaseGraphicsResources(vtkWindow* window)
{
  this->Impl->releaseGL(window);
}

void vtkPredictionBufferVolumeMapper::Render(vtkRenderer* ren, vtkVolume* vol)
{
  using Clock = std::chrono::steady_clock;
  const auto t0 = Clock::now();
  Internals& in = *this->Impl;
  // Until this frame is rendered the statistics say so: a frame refused below is blank.
  in.stats->SetValues(0, 0, 0, 0, 0, 0, 0, 0, 0.0, 0.0, 0.0, 0, 0, false, "not rendered", "none", in.cpu.name());
  in.stats->SetBackendReason("not rendered");
  in.stats->SetPredictionDetails(0, -1, false);
  in.stats->SetOpaqueDepth(false, false);
  in.stats->SetSampleDistance(1);
  if (!ren || !vol)
  {
    vtkErrorMacro("Render needs a renderer and a volume.");
    return;
  }
  vtkOpenGLRenderWindow* win = vtkOpenGLRenderWindow::SafeDownCast(ren->GetRenderWindow());
  if (!win)
  {
    vtkErrorMacro("vtkPredictionBufferVolumeMapper needs an OpenGL render window.");
    return;
  }

  // --- Input and scalars.
  if (vtkAlgorithm* alg = this->GetInputAlgorithm())
    alg->Update();
  vtkImageData* input = vtkImageData::SafeDownCast(this->GetInput());
  if (!input)
  {
    vtkErrorMacro("No vtkImageData input: vtkPredictionBufferVolumeMapper renders image data only.");
    return;
  }
  int cellFlag = 0;
  vtkDataArray* scalars = vtkAbstractMapper::GetScalars(
    input, this->ScalarMode, this->ArrayAccessMode, this->ArrayId, this->ArrayName, cellFlag);
  if (!scalars)
  {
    vtkErrorMacro("The input has no scalars to render (check SelectScalarArray and the scalar mode).");
    return;
  }
  if (cellFlag)
  {
    vtkErrorMacro("Cell scalars are not supported: the isosurface needs point scalars "
                  "(convert with vtkCellDataToPointData).");
    return;
  }
  pbvr::VolumeDesc desc;
  if (!scalarTypeOf(scalars->GetDataType(), desc.type))
  {
    vtkErrorMacro("Scalar type " << scalars->GetDataTypeAsString() << " is not supported.");
    return;
  }
  const int* ext = input->GetExtent();
  desc.dims = glm::ivec3(ext[1] - ext[0] + 1, ext[3] - ext[2] + 1, ext[5] - ext[4] + 1);
  if (desc.dims.x < 1 || desc.dims.y < 1 || desc.dims.z < 1 ||
    scalars->GetNumberOfTuples() < vtkIdType(desc.dims.x) * desc.dims.y * desc.dims.z)
  {
    vtkErrorMacro("The input's extent is empty or larger than its scalar array.");
    return;
  }
  // One component of an interleaved array is a strided view: no copy.
  const int64_t nc = scalars->GetNumberOfComponents();
  if (this->ScalarComponent >= nc)
  {
    vtkErrorMacro("ScalarComponent is " << this->ScalarComponent << " but the scalar array '"
                                        << (scalars->GetName() ? scalars->GetName() : "") << "' has " << nc
                                        << " component(s).");
    return;
  }
  desc.data = scalars->GetVoidPointer(this->ScalarComponent);
  desc.strides = { nc, nc * desc.dims.x, nc * desc.dims.x * int64_t(desc.dims.y) };
  const double* sp = input->GetSpacing();
  desc.spacing = glm::vec3(float(sp[0]), float(sp[1]), float(sp[2]));

  // --- Property: isovalue, colour, shading.
  vtkVolumeProperty* prop = vol->GetProperty();
  vtkContourValues* isoValues = prop ? prop->GetIsoSurfaceValues() : nullptr;
  if (!isoValues || isoValues->GetNumberOfContours() < 1)
  {
    vtkErrorMacro("No isovalue: set one with volumeProperty->GetIsoSurfaceValues()->SetValue(0, v).");
    return;
  }
  pbvr::FrameRequest req;
  req.isovalue = isoValues->GetValue(0);
  double rgb[3] = { 1.0, 1.0, 1.0 };
  if (prop->GetColorChannels(0) == 3 && prop->GetRGBTransferFunction(0))
    prop->GetRGBTransferFunction(0)->GetColor(req.isovalue, rgb);
  else if (prop->GetGrayTransferFunction(0))
    rgb[0] = rgb[1] = rgb[2] = prop->GetGrayTransferFunction(0)->GetValue(req.isovalue);
  req.shading.color = glm::vec3(float(rgb[0]), float(rgb[1]), float(rgb[2]));
  if (prop->GetShade(0))
  {
    req.shading.ambient = float(prop->GetAmbient(0));
    req.shading.diffuse = float(prop->GetDiffuse(0));
    req.shading.specular = float(prop->GetSpecular(0));
    req.shading.specularPower = float(prop->GetSpecularPower(0));
  }
  else
  {
    // Unshaded: the transfer function colour itself, as VTK's mappers draw it.
    req.shading.ambient = 1.0f;
    req.shading.diffuse = req.shading.specular = 0.0f;
  }

  // --- Geometry: index -> world and the camera.
  vtkNew<vtkMatrix4x4> extentShift;
  for (int a = 0; a < 3; ++a)
    extentShift->SetElement(a, 3, ext[2 * a]);
  req.indexToWorld = toGlm(vol->GetMatrix()) * toGlm(input->GetIndexToPhysicalMatrix()) * toGlm(extentShift);
  int width = 0, height = 0, x0 = 0, y0 = 0;
  ren->GetTiledSizeAndOrigin(&width, &height, &x0, &y0);
  if (width < 1 || height < 1)
    return;
  vtkCamera* cam = ren->GetActiveCamera();
  const double aspect = double(width) / double(height);
  req.worldToClip = toGlm(cam->GetCompositeProjectionTransformMatrix(aspect, -1, 1));
  double eye[3], focal[3];
  cam->GetPosition(eye);
  cam->GetFocalPoint(focal);
  req.eyeWorld = glm::dvec3(eye[0], eye[1], eye[2]);
  req.parallel = cam->GetParallelProjection() != 0;
  req.width = width;
  req.height = height;

  // Lights, as directional lights toward the surface (positional lights by their
  // direction to the focal point).
  vtkLightCollection* lights = ren->GetLights();
  vtkCollectionSimpleIterator lit;
  lights->InitTraversal(lit);
  while (vtkLight* light = lights->GetNextLight(lit))
  {
    if (!light->GetSwitch() || req.shading.lightCount >= pbvr::kMaxLights)
      continue;
    double p[3], f[3];
    if (light->LightTypeIsHeadlight())
    {
      std::copy(eye, eye + 3, p);
      std::copy(focal, focal + 3, f);
    }
    else
    {
      light->GetTransformedPosition(p);
      light->GetTransformedFocalPoint(f);
    }
    const glm::dvec3 d(p[0] - f[0], p[1] - f[1], p[2] - f[2]);
    if (glm::length(d) == 0.0)
      continue;
    const float k = float(light->GetIntensity());
    pbvr::Light& L = req.shading.lights[req.shading.lightCount++];
    L.direction = glm::vec3(glm::normalize(d));
    const double* dc = light->GetDiffuseColor();
    const double* sc = light->GetSpecularColor();
    L.diffuseColor = k * glm::vec3(float(dc[0]), float(dc[1]), float(dc[2]));
    L.specularColor = k * glm::vec3(float(sc[0]), float(sc[1]), float(sc[2]));
  }

  // --- Settings and the view's state.
  req.settings.predictionEnabled = this->PredictionEnabled;
  req.settings.fullRefreshInterval = this->FullRefreshInterval;
  req.settings.kappaMin = float(this->KappaMin);
  req.settings.kappaMax = float(this->KappaMax);
  req.settings.brickSize = this->BrickSize;
  req.settings.refinementIterations = this->RefinementIterations;
  req.settings.normalOrder = this->NormalOrder;
  req.settings.sparseOnly = this->SparseOnly;
  req.settings.refreshMode = this->RefreshMode == ROLLING ? pbvr::RefreshMode::Rolling : pbvr::RefreshMode::Periodic;
  req.settings.silhouetteVoxels = float(this->SilhouetteThreshold);
  req.settings.keepMisses = this->KeepMisses;
  req.settings.certifyLocal = this->CertifyLocal;
  req.settings.retraverseLostHits = this->RetraverseLostHits;
  req.settings.searchNeighbourDepths = this->SearchNeighbourDepths;
  req.settings.predictor = this->Predictor == REPROJECTION ? pbvr::Predictor::Reprojection
    : this->Predictor == ADAPTIVE                          ? pbvr::Predictor::Adaptive
                                                           : pbvr::Predictor::SamePixel;
  req.settings.intersectionMode =
    this->IntersectionMode == EXACT ? pbvr::IntersectionMode::Exact : pbvr::IntersectionMode::Linear;
  req.volume = desc;
  req.dataVersion = std::max(input->GetMTime(), scalars->GetMTime());
  vtkRenderWindowInteractor* iren = win->GetInteractor();
  const double stillRate = this->StillUpdateRate >= 0.0 ? this->StillUpdateRate
    : iren                                              ? iren->GetStillUpdateRate()
                                                        : -1.0;
  req.still = stillRate >= 0.0 && win->GetDesiredUpdateRate() <= stillRate;
  req.interactive = this->PreviewIsovalueChanges && stillRate >= 0.0 && !req.still;

  // --- Backend: AUTO takes CUDA where the build has it and a device exists.
  pbvr::Renderer* backend = &in.cpu;
  std::string backendReason = "requested";
  if (this->Backend != CPU)
  {
    if (!in.cudaProbed)
    {
      in.cuda = pbvr::CudaRenderer::create(&in.cudaWhy);
      in.cudaProbed = true;
    }
    const char* how = this->Backend == AUTO ? "auto: " : "requested: ";
    if (in.cuda)
    {
      backend = in.cuda.get();
      backendReason = how + ("CUDA device " + in.cudaWhy);
    }
    else if (this->Backend == CUDA)
    {
      vtkErrorMacro("The CUDA backend was requested but cannot run: " << in.cudaWhy
                                                                      << "; rendering this frame on the CPU.");
      backendReason = "cuda requested, " + in.cudaWhy + ": CPU fallback";
    }
    else
      backendReason = how + in.cudaWhy;
  }
  if (in.cuda)
  {
    in.cuda->blockWidth = this->CudaBlockSize[0];
    in.cuda->blockHeight = this->CudaBlockSize[1];
  }
  // One informational line the first time in the process, and again only when the
  // choice changes (many mappers, as in ParaView, do not repeat it).
  const std::string backendLine = std::string(backend->name()) + " backend (" + backendReason + ")";
  if (this->Backend != CUDA || backend != &in.cpu)
  {
    static std::mutex logMutex;
    static std::string lastLogged;
    const std::lock_guard<std::mutex> lock(logMutex);
    if (backendLine != lastLogged)
    {
      vtkLog(INFO, "vtkPredictionBufferVolumeMapper: " << backendLine << ".");
      lastLogged = backendLine;
    }
  }

  Internals::ViewState& vs = in.views[ren];
  in.lastRenderer = ren;
  static_assert(pbvr::kMaxPreviewSampleDistance == 16, "the clamps of the preview's sample distances");
  req.previewSampleDistance = this->AutoAdjustPreviewSampleDistance
    ? pbvr::previewSampleDistanceFor(vs.lastPreview.distance > 0 ? vs.lastPreview : vs.lastFullFrame,
        int64_t(width) * height, 1e3 * vol->GetAllocatedRenderTime(),
        this->PreviewSampleDistance, this->MaximumPreviewSampleDistance)
    : this->PreviewSampleDistance;
  vs.view.prediction.maxPredictionAngleDeg = float(this->MaximumPredictionAngle);
  // Stop rays at the opaque geometry already drawn (volumes render after it). A depth
  // buffer with nothing drawn is not passed on: every pixel would look its depth up for
  // nothing, and kept misses (KeepMisses) would be refused everywhere. Only a prop other
  // than a volume, in this renderer or one drawn before it, can have drawn any; without
  // one the buffer is not even read (3.3 ms of a 512^2 frame on Mesa). The depth test
  // of the display pass keeps the picture right either way: reading the depth only saves
  // the rays' work behind the geometry.
  const bool readDepth = mayHoldOpaqueGeometry(win, ren);
  if (readDepth)
  {
    vs.opaqueDepth.resize(size_t(width) * size_t(height));
    if (in.readOpaqueDepth(win, vs, x0, y0, width, height) &&
      std::any_of(vs.opaqueDepth.begin(), vs.opaqueDepth.end(), [](float z) { return z < 1.0f; }))
      req.opaqueDepth = vs.opaqueDepth.data();
  }
  else
    std::vector<float>().swap(vs.opaqueDepth); // not held for a scene that needs none

  in.cpu.setThreads(this->NumberOfThreads);
  pbvr::FrameStatistics fs;
  in.lastVolume = desc;
  in.lastScalars = scalars;
  in.lastComponent = this->ScalarComponent;
  pbvr::Status status = backend->render(req, in.bricks, vs.view, fs);
  if (status != pbvr::Status::Ok && backend != &in.cpu)
  {
    // The device could not render the frame (a CUDA error, a block it cannot run): the
    // CPU renders it, unless the request itself is at fault, which it reports below.
    const pbvr::Status cudaStatus = status;
    status = in.cpu.render(req, in.bricks, vs.view, fs);
    if (status == pbvr::Status::Ok)
    {
      vtkErrorMacro("The CUDA backend could not render this frame ("
        << pbvr::statusMessage(cudaStatus)
        << (in.cuda->lastError().empty() ? "" : ": " + in.cuda->lastError()) << ", block "
        << this->CudaBlockSize[0] << "x" << this->CudaBlockSize[1] << "); it was rendered on the CPU.");
      backend = &in.cpu;
      backendReason = "cuda failed: CPU fallback";
    }
  }
  if (status != pbvr::Status::Ok)
  {
    vtkErrorMacro("Frame not rendered: " << pbvr::statusMessage(status));
    return;
  }

  // Ghost cells are sampled, so interpolation and normals at a piece boundary see what one
  // piece would, but hits in them are not shown: the piece that owns those cells draws
  // them, and the composited picture is the one-piece picture, seams included.
  glm::vec3 ownedLo, ownedHi;
  if (nonGhostRegion(input, ownedLo, ownedHi))
  {
    pbvr::FrameParams rays;
    rays.width = width;
    rays.height = height;
    rays.camera = pbvr::cameraOf(req);
    const float* t = vs.view.prediction.read();
    const float eps = 1e-3f; // a hit on the shared boundary plane is drawn by both pieces, alike
    for (int y = 0; y < height; ++y)
      for (int x = 0; x < width; ++x)
      {
        const size_t i = size_t(y) * size_t(width) + size_t(x);
        if (vs.view.rgba[4 * i + 3] == 0 || t[i] < 0.0f)
          continue;
        const pbvr::PixelRay r = pbvr::makePixelRay(rays, desc.dims, x, y);
        const glm::vec3 p = r.ray.origin + t[i] * r.ray.dir;
        if (glm::any(glm::lessThan(p, ownedLo - eps)) || glm::any(glm::greaterThan(p, ownedHi + eps)))
          vs.view.rgba[4 * i + 3] = 0;
      }
  }

  // --- Display: colour and true window depth through a full-viewport quad.
  if (!vs.colour)
  {
    vs.colour = vtkSmartPointer<vtkTextureObject>::New();
    vs.depth = vtkSmartPointer<vtkTextureObject>::New();
  }
  vs.colour->SetContext(win);
  vs.depth->SetContext(win);
  vs.colour->Create2DFromRaw(width, height, 4, VTK_UNSIGNED_CHAR, vs.view.rgba.data());
  vs.depth->Create2DFromRaw(width, height, 1, VTK_FLOAT, vs.view.depth.data());
  if (!vs.quad)
  {
    std::string fsSource = vtkOpenGLRenderUtilities::GetFullScreenQuadFragmentShaderTemplate();
    vtkShaderProgram::Substitute(fsSource, "//VTK::FSQ::Decl", "uniform sampler2D colourTex;\nuniform sampler2D depthTex;\n");
    vtkShaderProgram::Substitute(fsSource, "//VTK::FSQ::Impl",
      "vec4 c = texture2D(colourTex, texCoord);\n"
      "if (c.a == 0.0) discard;\n"
      "gl_FragData[0] = c;\n"
      "gl_FragDepth = texture2D(depthTex, texCoord).r;\n");
    vs.quad = std::make_unique<vtkOpenGLQuadHelper>(
      win, vtkOpenGLRenderUtilities::GetFullScreenQuadVertexShader().c_str(), fsSource.c_str(), "");
  }
  else
    win->GetShaderCache()->ReadyShaderProgram(vs.quad->Program);
  if (!vs.quad->Program || !vs.quad->Program->GetCompiled())
  {
    vtkErrorMacro("The display shader did not compile.");
    return;
  }
  vtkOpenGLState* ostate = win->GetState();
  vtkOpenGLState::ScopedglEnableDisable depthTest(ostate, GL_DEPTH_TEST);
  vtkOpenGLState::ScopedglEnableDisable blend(ostate, GL_BLEND);
  vtkOpenGLState::ScopedglDepthMask depthMask(ostate);
  vtkOpenGLState::ScopedglDepthFunc depthFunc(ostate);
  ostate->vtkglEnable(GL_DEPTH_TEST);
  ostate->vtkglDisable(GL_BLEND);
  ostate->vtkglDepthMask(GL_TRUE);
  ostate->vtkglDepthFunc(GL_LEQUAL);
  vs.colour->Activate();
  vs.depth->Activate();
  vs.quad->Program->SetUniformi("colourTex", vs.colour->GetTextureUnit());
  vs.quad->Program->SetUniformi("depthTex", vs.depth->GetTextureUnit());
  vs.quad->Render();
  vs.depth->Deactivate();
  vs.colour->Deactivate();
  vs.width = width;
  vs.height = height;

  const double frameMs = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  const pbvr::PreviewCost cost{ fs.sampleDistance, int64_t(width) * height, fs.timeMs - fs.brickBuildMs,
    std::max(0.0, frameMs - fs.timeMs) };
  if (fs.kind == pbvr::FrameKind::SparsePreview)
    vs.lastPreview = cost;
  else if (fs.kind != pbvr::FrameKind::Predicted)
    vs.lastFullFrame = cost;
  using pbvr::TraversalKind;
  in.stats->SetValues(vtkTypeInt64(fs.pixels[int(TraversalKind::None)]), vtkTypeInt64(fs.pixels[int(TraversalKind::Full)]),
    vtkTypeInt64(fs.pixels[int(TraversalKind::Sparse)]), vtkTypeInt64(fs.pixels[int(TraversalKind::Local)]),
    vtkTypeInt64(fs.hits), vtkTypeInt64(fs.samples), vtkTypeInt64(fs.cells), vtkTypeInt64(fs.bricksSkipped), frameMs,
    fs.timeMs, fs.brickBuildMs, vtkTypeInt64(fs.bufferBytes), vtkTypeInt64(fs.frameIndex),
    fs.kind == pbvr::FrameKind::Predicted, pbvr::toString(fs.kind), pbvr::toString(fs.invalidation),
    backend->name());
  in.stats->SetBackendReason(backendReason.c_str());
  in.stats->SetPredictionDetails(vtkTypeInt64(fs.pixels[int(TraversalKind::KeptMiss)]), fs.motionRadius, fs.reprojected);
  in.stats->SetOpaqueDepth(readDepth, req.opaqueDepth != nullptr);
  in.stats->SetSampleDistance(fs.sampleDistance);
}

const char* vtkPredictionBufferVolumeMapper::GetCpuCode()
{
  return pbvr::toString(pbvr::bestCpuCode());
}

vtkImageData* vtkPredictionBufferVolumeMapper::GetPredictionImage(vtkRenderer* ren)
{
  Internals& in = *this->Impl;
  vtkImageData* img = in.predictionImage;
  Internals::ViewState* vs = in.find(ren);
  if (!vs || vs->width < 1)
  {
    img->Initialize();
    return img;
  }
  const int n = vs->width * vs->height;
  img->SetDimensions(vs->width, vs->height, 1);
  img->AllocateScalars(VTK_UNSIGNED_CHAR, 3);
  auto* px = static_cast<unsigned char*>(img->GetScalarPointer());
  colourPrediction(vs->view.prediction.read(), n, px);
  img->Modified();
  return img;
}

bool vtkPredictionBufferVolumeMapper::WriteFrameEXR(const char* path, vtkRenderer* ren)
{
  Internals::ViewState* vs = this->Impl->find(ren);
  if (!path || !vs || vs->width < 1)
  {
    vtkErrorMacro("WriteFrameEXR: no rendered frame to write" << (path ? "" : " (no path)") << ".");
    return false;
  }
  const int w = vs->width, h = vs->height;
  const size_t n = size_t(w) * size_t(h);
  // EXR rows run top to bottom; the frame's run bottom to top.
  std::vector<float> channels[7];
  for (auto& c : channels)
    c.resize(n);
  const float* pred = vs->view.prediction.read();
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
    {
      const size_t src = size_t(y) * w + x, dst = size_t(h - 1 - y) * w + x;
      for (int k = 0; k < 4; ++k)
        channels[k][dst] = vs->view.rgba[4 * src + k] / 255.0f;
      channels[4][dst] = vs->view.depth[src];
      channels[5][dst] = pred[src] >= 0.0f ? pred[src] : -1.0f;
      channels[6][dst] = float(int(pbvr::predictionState(pred[src])));
    }
  const char* names[7] = { "R", "G", "B", "A", "Z", "T", "S" };
  try
  {
    Imf::Header header(w, h);
    Imf::FrameBuffer fb;
    for (int k = 0; k < 7; ++k)
    {
      header.channels().insert(names[k], Imf::Channel(Imf::FLOAT));
      fb.insert(names[k],
        Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(channels[k].data()), sizeof(float), sizeof(float) * w));
    }
    Imf::OutputFile file(path, header);
    file.setFrameBuffer(fb);
    file.writePixels(h);
  }
  catch (const std::exception& e)
  {
    vtkErrorMacro("WriteFrameEXR: cannot write " << path << ": " << e.what());
    return false;
  }
  return true;
}

void vtkPredictionBufferVolumeMapper::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
  os << indent << "PredictionEnabled: " << this->PredictionEnabled << "\n";
  os << indent << "FullRefreshInterval: " << this->FullRefreshInterval << "\n";
  os << indent << "SparseOnly: " << this->SparseOnly << "\n";
  os << indent << "RefreshMode: " << (this->RefreshMode == ROLLING ? "rolling" : "periodic") << "\n";
  os << indent << "SilhouetteThreshold: " << this->SilhouetteThreshold << "\n";
  os << indent << "KeepMisses: " << this->KeepMisses << "\n";
  os << indent << "CertifyLocal: " << this->CertifyLocal << "\n";
  os << indent << "RetraverseLostHits: " << this->RetraverseLostHits << "\n";
  os << indent << "SearchNeighbourDepths: " << this->SearchNeighbourDepths << "\n";
  os << indent << "Predictor: "
     << (this->Predictor == REPROJECTION ? "reprojection" : this->Predictor == ADAPTIVE ? "adaptive" : "same pixel")
     << "\n";
  os << indent << "KappaMin: " << this->KappaMin << "\n";
  os << indent << "KappaMax: " << this->KappaMax << "\n";
  os << indent << "BrickSize: " << this->BrickSize << "\n";
  os << indent << "RefinementIterations: " << this->RefinementIterations << "\n";
  os << indent << "NormalOrder: " << this->NormalOrder << "\n";
  os << indent << "IntersectionMode: " << (this->IntersectionMode == EXACT ? "exact" : "linear") << "\n";
  os << indent << "Backend: " << (this->Backend == CUDA ? "cuda" : this->Backend == CPU ? "cpu" : "auto") << "\n";
  os << indent << "CudaBlockSize: " << this->CudaBlockSize[0] << " x " << this->CudaBlockSize[1] << "\n";
  os << indent << "NumberOfThreads: " << this->NumberOfThreads << "\n";
  os << indent << "ScalarComponent: " << this->ScalarComponent << "\n";
  os << indent << "MaximumPredictionAngle: " << this->MaximumPredictionAngle << "\n";
  os << indent << "StillUpdateRate: " << this->StillUpdateRate << "\n";
  os << indent << "PreviewIsovalueChanges: " << this->PreviewIsovalueChanges << "\n";
  os << indent << "PreviewSampleDistance: " << this->PreviewSampleDistance << "\n";
  os << indent << "AutoAdjustPreviewSampleDistance: " << this->AutoAdjustPreviewSampleDistance << "\n";
  os << indent << "MaximumPreviewSampleDistance: " << this->MaximumPreviewSampleDistance << "\n";
}
