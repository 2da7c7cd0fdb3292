// WriteFrameEXR read back with OpenEXR: the seven channels exist, Z is the window depth
// of the frame (EXR rows run top to bottom, the window's bottom to top), alpha and T
// agree with the prediction state S, and RGB is what the window shows. A path that
// cannot be written and a mapper with no frame both give false with an error.
#include "pbvrMeasurement.h"

#include "vtkCommand.h"
#include "vtkTestErrorObserver.h"
#include "vtkTesting.h"

#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>

#include <cstdio>

int TestPredictionBufferEXR(int argc, char* argv[])
{
  using namespace pbvrMeasurement;
  vtkNew<vtkTesting> testing;
  testing->AddArguments(argc, argv);
  const std::string path = std::string(testing->GetTempDirectory()) + "/TestPredictionBufferEXR.exr";

  vtkSmartPointer<vtkImageData> image = ReadVolume(std::string(PBVR_DATA_DIR) + "/neghip/neghip.vti");
  if (!image)
    return EXIT_FAILURE;
  // Not square, so that a transposed or wrongly flipped read shows.
  IsoScene scene(image, 87.0, 256, 192);
  SetObliqueCamera(scene.Renderer, image);
  scene.Window->Render();
  // A predicted frame: its buffer holds every state a frame can leave (hit, box missed,
  // surface missed).
  scene.Renderer->GetActiveCamera()->Azimuth(1.0);
  scene.Window->Render();
  const std::vector<float> zWindow = ReadDepth(scene.Renderer);
  const std::vector<unsigned char> rgbWindow = ReadColour(scene.Renderer);
  if (!scene.Mapper->WriteFrameEXR(path.c_str(), scene.Renderer))
  {
    std::cerr << "WriteFrameEXR(" << path << ") returned false.\n";
    return EXIT_FAILURE;
  }

  int failed = 0;
  const char* names[7] = { "R", "G", "B", "A", "Z", "T", "S" };
  std::vector<float> ch[7];
  int w = 0, h = 0;
  try
  {
    Imf::InputFile file(path.c_str());
    const Imath::Box2i dw = file.header().dataWindow();
    w = dw.max.x - dw.min.x + 1;
    h = dw.max.y - dw.min.y + 1;
    Imf::FrameBuffer fb;
    for (int k = 0; k < 7; ++k)
    {
      const Imf::Channel* c = file.header().channels().findChannel(names[k]);
      if (!c || c->type != Imf::FLOAT)
      {
        std::cerr << "Channel " << names[k] << (c ? " is not FLOAT" : " is missing") << ".\n";
        return EXIT_FAILURE;
      }
      ch[k].assign(size_t(w) * size_t(h), -99.0f);
      fb.insert(names[k],
        Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(ch[k].data()), sizeof(float), sizeof(float) * w));
    }
    file.setFrameBuffer(fb);
    file.readPixels(dw.min.y, dw.max.y);
  }
  catch (const std::exception& e)
  {
    std::cerr << "Cannot read " << path << ": " << e.what() << "\n";
    return EXIT_FAILURE;
  }
  if (w != 256 || h != 192)
  {
    std::cerr << "EXR is " << w << "x" << h << ", expected 256x192.\n";
    return EXIT_FAILURE;
  }

  double maxDz = 0.0;
  int maxDrgb = 0;
  vtkIdType states[4] = { 0, 0, 0, 0 }, badAlpha = 0, badT = 0, badS = 0;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
    {
      const size_t e = size_t(y) * w + x, g = size_t(h - 1 - y) * w + x; // EXR row y is window row h-1-y
      const float a = ch[3][e], t = ch[5][e], s = ch[6][e];
      const bool hit = s == 0.0f;
      if (s == 0.0f || s == 1.0f || s == 2.0f || s == 3.0f)
        ++states[int(s)];
      else
        ++badS;
      badAlpha += hit ? a != 1.0f : a != 0.0f;
      badT += hit != (t >= 0.0f);
      maxDz = std::max(maxDz, std::abs(double(ch[4][e]) - zWindow[g]));
      if (hit)
        for (int k = 0; k < 3; ++k)
          maxDrgb = std::max(maxDrgb, std::abs(int(ch[k][e] * 255.0f + 0.5f) - int(rgbWindow[3 * g + k])));
    }
  std::printf("EXR %dx%d: S hit %lld, surface missed %lld, box missed %lld, no information %lld; max |Z - window "
              "depth| %g; max RGB difference to the window %d/255\n",
    w, h, static_cast<long long>(states[0]), static_cast<long long>(states[1]), static_cast<long long>(states[2]),
    static_cast<long long>(states[3]), maxDz, maxDrgb);

  if (badS || states[0] == 0 || states[1] == 0 || states[2] == 0 || states[3] != 0)
  {
    std::cerr << "S: " << badS << " values that are no state; a predicted frame should leave hits, surface misses "
              << "and box misses, and no pixel without information.\n";
    failed = 1;
  }
  if (badAlpha || badT)
  {
    std::cerr << badAlpha << " pixels with A != (S == 0), " << badT << " pixels with (T >= 0) != (S == 0).\n";
    failed = 1;
  }
  // The window's depth buffer holds the same floats quantised to 24 bits (6e-8).
  if (!(maxDz <= 1e-6))
  {
    std::cerr << "Z differs from the window depth by up to " << maxDz << " (rows flipped?).\n";
    failed = 1;
  }
  if (maxDrgb != 0)
  {
    std::cerr << "RGB differs from the window's colour by up to " << maxDrgb << "/255.\n";
    failed = 1;
  }

  // Expected errors: observed, so they are not printed (the test would fail on "ERR|").
  vtkNew<vtkTest::ErrorObserver> errors;
  scene.Mapper->AddObserver(vtkCommand::ErrorEvent, errors);
  const std::string unwritable = std::string(testing->GetTempDirectory()) + "/no-such-directory/frame.exr";
  if (scene.Mapper->WriteFrameEXR(unwritable.c_str(), scene.Renderer) || !errors->GetError() ||
    errors->GetErrorMessage().find("cannot write") == std::string::npos)
  {
    std::cerr << "WriteFrameEXR(" << unwritable << ") should return false with a \"cannot write\" error; error: \""
              << errors->GetErrorMessage() << "\".\n";
    failed = 1;
  }
  errors->Clear();
  vtkNew<vtkPredictionBufferVolumeMapper> unused;
  unused->AddObserver(vtkCommand::ErrorEvent, errors);
  if (unused->WriteFrameEXR(path.c_str()) || !errors->GetError())
  {
    std::cerr << "WriteFrameEXR on a mapper that rendered nothing should return false with an error.\n";
    failed = 1;
  }
  return failed;
}
