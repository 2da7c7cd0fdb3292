#include "vtkPredictionBufferIsosurfaceRepresentation.h"

#include "vtkColorTransferFunction.h"
#include "vtkContourValues.h"
#include "vtkImageData.h"
#include "vtkInformation.h"
#include "vtkInformationVector.h"
#include "vtkMultiProcessController.h"
#include "vtkObjectFactory.h"
#include "vtkPVLODVolume.h"
#include "vtkPredictionBufferVolumeMapper.h"
#include "vtkStreamingDemandDrivenPipeline.h"
#include "vtkVolumeProperty.h"

vtkStandardNewMacro(vtkPredictionBufferIsosurfaceRepresentation);

vtkPredictionBufferIsosurfaceRepresentation::vtkPredictionBufferIsosurfaceRepresentation()
{
  vtkPredictionBufferVolumeMapper* mapper = vtkPredictionBufferVolumeMapper::New();
  this->Mapper = mapper;
  this->VolumeMapper.TakeReference(mapper);
  // Between ParaView's still (0.002) and interactive (5) desired update rates.
  mapper->SetStillUpdateRate(1.0);
  this->Actor->SetMapper(mapper);
}

vtkPredictionBufferIsosurfaceRepresentation::~vtkPredictionBufferIsosurfaceRepresentation() =
  default;

void vtkPredictionBufferIsosurfaceRepresentation::SetSurfaceColor(double r, double g, double b)
{
  this->SurfaceColor[0] = r;
  this->SurfaceColor[1] = g;
  this->SurfaceColor[2] = b;
}

void vtkPredictionBufferIsosurfaceRepresentation::SetPredictionEnabled(bool enabled)
{
  this->Mapper->SetPredictionEnabled(enabled);
}

void vtkPredictionBufferIsosurfaceRepresentation::SetFullRefreshInterval(int alpha)
{
  this->Mapper->SetFullRefreshInterval(alpha);
}

void vtkPredictionBufferIsosurfaceRepresentation::SetRefreshMode(int mode)
{
  this->Mapper->SetRefreshMode(mode);
}

void vtkPredictionBufferIsosurfaceRepresentation::SetCertifyLocal(bool on)
{
  this->Mapper->SetCertifyLocal(on);
}

void vtkPredictionBufferIsosurfaceRepresentation::SetRetraverseLostHits(bool on)
{
  this->Mapper->SetRetraverseLostHits(on);
}

void vtkPredictionBufferIsosurfaceRepresentation::SetSearchNeighbourDepths(bool on)
{
  this->Mapper->SetSearchNeighbourDepths(on);
}

void vtkPredictionBufferIsosurfaceRepresentation::SetKeepMisses(bool on)
{
  this->Mapper->SetKeepMisses(on);
}

void vtkPredictionBufferIsosurfaceRepresentation::SetPredictor(int predictor)
{
  this->Mapper->SetPredictor(predictor);
}

void vtkPredictionBufferIsosurfaceRepresentation::SetSilhouetteThreshold(double voxels)
{
  this->Mapper->SetSilhouetteThreshold(voxels);
}

void vtkPredictionBufferIsosurfaceRepresentation::SetKappaMin(double kappa)
{
  this->Mapper->SetKappaMin(kappa);
}

void vtkPredictionBufferIsosurfaceRepresentation::SetKappaMax(double kappa)
{
  this->Mapper->SetKappaMax(kappa);
}

void vtkPredictionBufferIsosurfaceRepresentation::SetBrickSize(int cells)
{
  this->Mapper->SetBrickSize(cells);
}

void vtkPredictionBufferIsosurfaceRepresentation::SetRefinementIterations(int iterations)
{
  this->Mapper->SetRefinementIterations(iterations);
}

void vtkPredictionBufferIsosurfaceRepresentation::SetNormalOrder(int order)
{
  this->Mapper->SetNormalOrder(order);
}

void vtkPredictionBufferIsosurfaceRepresentation::SetIntersectionMode(int mode)
{
  this->Mapper->SetIntersectionMode(mode);
}

void vtkPredictionBufferIsosurfaceRepresentation::SetBackend(int backend)
{
  this->Mapper->SetBackend(backend);
}

int vtkPredictionBufferIsosurfaceRepresentation::RequestUpdateExtent(
  vtkInformation* request, vtkInformationVector** inputVector, vtkInformationVector* outputVector)
{
  if (!this->Superclass::RequestUpdateExtent(request, inputVector, outputVector))
    return 0;
  vtkMultiProcessController* controller = vtkMultiProcessController::GetGlobalController();
  if (!controller || controller->GetNumberOfProcesses() < 2)
    return 1;
  for (int port = 0; port < this->GetNumberOfInputPorts(); ++port)
    for (int i = 0; i < inputVector[port]->GetNumberOfInformationObjects(); ++i)
      inputVector[port]->GetInformationObject(i)->Set(
        vtkStreamingDemandDrivenPipeline::UPDATE_NUMBER_OF_GHOST_LEVELS(), GhostLevels);
  return 1;
}

int vtkPredictionBufferIsosurfaceRepresentation::RequestData(
  vtkInformation* request, vtkInformationVector** inputVector, vtkInformationVector* outputVector)
{
  // The superclass caches a copy of the input cropped to its non-ghost cells and takes
  // the bounds for compositing from it: kept. The mapper gets the piece with its ghost
  // layers instead (it hides the hits in them).
  if (!this->Superclass::RequestData(request, inputVector, outputVector))
    return 0;
  vtkImageData* input = inputVector[0]->GetNumberOfInformationObjects() == 1
    ? vtkImageData::GetData(inputVector[0], 0)
    : nullptr;
  if (input && input->HasAnyGhostCells() && vtkImageData::SafeDownCast(this->Cache))
  {
    vtkNew<vtkImageData> withGhosts;
    withGhosts->ShallowCopy(input);
    this->Cache = withGhosts.GetPointer();
    this->VolumeMapper->SetInputData(withGhosts);
  }
  return 1;
}

void vtkPredictionBufferIsosurfaceRepresentation::UpdateMapperParameters()
{
  this->Superclass::UpdateMapperParameters();
  if (!this->Property)
    return;

  // The isovalue is applied here, at every render, rather than through the superclass's
  // isosurface list: that list belongs to the "Volume" representation's properties.
  vtkContourValues* values = this->Property->GetIsoSurfaceValues();
  if (values->GetNumberOfContours() != 1 || values->GetValue(0) != this->Isovalue)
  {
    values->SetNumberOfContours(1);
    values->SetValue(0, this->Isovalue);
  }

  vtkColorTransferFunction* current = this->Property->GetRGBTransferFunction(0);
  if (current && current != this->SolidColor.GetPointer())
    this->ColorMap = current;
  if (this->MapIsovalueColor && this->ColorMap)
  {
    this->Property->SetColor(this->ColorMap);
  }
  else
  {
    double rgb[3];
    this->SolidColor->GetColor(this->Isovalue, rgb);
    if (this->SolidColor->GetSize() != 1 || rgb[0] != this->SurfaceColor[0] ||
      rgb[1] != this->SurfaceColor[1] || rgb[2] != this->SurfaceColor[2])
    {
      this->SolidColor->RemoveAllPoints();
      this->SolidColor->AddRGBPoint(0.0, this->SurfaceColor[0], this->SurfaceColor[1], this->SurfaceColor[2]);
    }
    this->Property->SetColor(this->SolidColor);
  }
}

void vtkPredictionBufferIsosurfaceRepresentation::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
  os << indent << "Isovalue: " << this->Isovalue << "\n";
  os << indent << "SurfaceColor: " << this->SurfaceColor[0] << " " << this->SurfaceColor[1] << " "
     << this->SurfaceColor[2] << "\n";
  os << indent << "MapIsovalueColor: " << this->MapIsovalueColor << "\n";
  os << indent << "Mapper:\n";
  this->Mapper->PrintSelf(os, indent.GetNextIndent());
}
