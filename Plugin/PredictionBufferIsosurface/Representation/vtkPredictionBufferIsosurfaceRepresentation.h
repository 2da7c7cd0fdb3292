/**
 * @class   vtkPredictionBufferIsosurfaceRepresentation
 * @brief   ParaView representation of image data as a prediction-buffer ray-cast isosurface.
 *
 * A vtkImageVolumeRepresentation whose volume mapper is vtkPredictionBufferVolumeMapper.
 * Everything the superclass does is kept: the scalar array is the one chosen for
 * colouring (ColorArrayName), pieces are delivered and composited by ParaView as for
 * "Volume", and the outline stands in where the data is absent (the client of a
 * pvserver). What is added: one isovalue, a surface colour (or the colour map at the
 * isovalue), and the mapper's speed/accuracy settings, forwarded to the mapper.
 *
 * Still and interactive renders: ParaView marks a still render by setting the render
 * window's desired update rate to 0.002 and an interactive one by 5
 * (vtkPVRenderView::StillRender/InteractiveRender). The mapper is told to treat rates
 * at or below 1 as still (vtkPredictionBufferVolumeMapper::SetStillUpdateRate), so
 * interactive renders use the prediction buffer and still renders are fully traversed,
 * with or without an interactor (pvbatch has none).
 *
 * Distributed data: each rank asks for its piece with GhostLevels layers of the
 * neighbouring pieces' cells and keeps them (the superclass crops them away). The mapper
 * samples the ghost cells, so trilinear interpolation and the central differences of the
 * normals at a piece boundary see the same values as on one rank, and it hides hits in
 * ghost cells: the rank that owns them draws them. The bounds reported for compositing
 * are those of the piece without its ghosts, so the pieces do not overlap.
 */
#ifndef vtkPredictionBufferIsosurfaceRepresentation_h
#define vtkPredictionBufferIsosurfaceRepresentation_h

#include "pbvrIsosurfaceRepresentationModule.h" // for export macro
#include "vtkImageVolumeRepresentation.h"
#include "vtkNew.h"          // for vtkNew
#include "vtkSmartPointer.h" // for vtkSmartPointer

class vtkColorTransferFunction;
class vtkPredictionBufferVolumeMapper;

class PBVRISOSURFACEREPRESENTATION_EXPORT vtkPredictionBufferIsosurfaceRepresentation
  : public vtkImageVolumeRepresentation
{
public:
  static vtkPredictionBufferIsosurfaceRepresentation* New();
  vtkTypeMacro(vtkPredictionBufferIsosurfaceRepresentation, vtkImageVolumeRepresentation);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  // The setters below keep the value for the next render (UpdateMapperParameters) and
  // do not mark the representation modified: that would re-deliver the data and
  // rebuild the mapper's brick statistics for a change that needs neither.

  ///@{
  /// The isovalue of the surface, in the units of the selected array.
  void SetIsovalue(double value) { this->Isovalue = value; }
  vtkGetMacro(Isovalue, double);
  ///@}

  ///@{
  /// Colour of the surface when MapIsovalueColor is off (default light grey).
  void SetSurfaceColor(double r, double g, double b);
  vtkGetVector3Macro(SurfaceColor, double);
  ///@}

  ///@{
  /// Off (default): the surface has SurfaceColor. On: the colour map's colour at the
  /// isovalue (as vtkGPUVolumeRayCastMapper colours an isosurface).
  void SetMapIsovalueColor(bool on) { this->MapIsovalueColor = on; }
  vtkGetMacro(MapIsovalueColor, bool);
  ///@}

  ///@{
  /// Forwarded to vtkPredictionBufferVolumeMapper (see its documentation).
  void SetPredictionEnabled(bool enabled);
  void SetFullRefreshInterval(int alpha);
  void SetRefreshMode(int mode);
  void SetCertifyLocal(bool on);
  void SetRetraverseLostHits(bool on);
  void SetSearchNeighbourDepths(bool on);
  void SetKeepMisses(bool on);
  void SetPredictor(int predictor);
  void SetSilhouetteThreshold(double voxels);
  void SetKappaMin(double kappa);
  void SetKappaMax(double kappa);
  void SetBrickSize(int cells);
  void SetRefinementIterations(int iterations);
  void SetNormalOrder(int order);
  void SetIntersectionMode(int mode);
  void SetBackend(int backend);
  ///@}

  /// The mapper this representation renders with.
  vtkPredictionBufferVolumeMapper* GetPredictionBufferMapper() const { return this->Mapper; }

protected:
  vtkPredictionBufferIsosurfaceRepresentation();
  ~vtkPredictionBufferIsosurfaceRepresentation() override;

  /// The superclass's parameters, then the isovalue and the surface colour.
  void UpdateMapperParameters() override;

  /// Asks for GhostLevels ghost layers when the data is split into several pieces.
  int RequestUpdateExtent(vtkInformation*, vtkInformationVector**, vtkInformationVector*) override;

  /// The superclass's delivery, then the piece with its ghost layers for the mapper.
  int RequestData(vtkInformation*, vtkInformationVector**, vtkInformationVector*) override;

  /// Ghost layers per piece face: 4th-order normals sample 2 voxels from a hit in the
  /// piece's last cell, and each sample is interpolated from the next point out: 3.
  static constexpr int GhostLevels = 3;

  double Isovalue = 0.0;
  double SurfaceColor[3] = { 0.9, 0.9, 0.9 };
  bool MapIsovalueColor = false;

private:
  vtkPredictionBufferIsosurfaceRepresentation(
    const vtkPredictionBufferIsosurfaceRepresentation&) = delete;
  void operator=(const vtkPredictionBufferIsosurfaceRepresentation&) = delete;

  vtkPredictionBufferVolumeMapper* Mapper; // owned by the superclass's VolumeMapper
  vtkNew<vtkColorTransferFunction> SolidColor;
  // The colour map ParaView last gave the volume property (vtkVolumeRepresentation::SetColor),
  // kept while the property shows SolidColor instead.
  vtkSmartPointer<vtkColorTransferFunction> ColorMap;
};

#endif
