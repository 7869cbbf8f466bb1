#include "image.hpp"

#include <vtkImageData.h>
#include <vtkNew.h>
#include <vtkPNGReader.h>
#include <vtkPNGWriter.h>
#include <vtkUnsignedCharArray.h>

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <stdexcept>

namespace sphx::scenes {

std::vector<std::uint8_t> encodePng(const Image& image) {
  vtkNew<vtkImageData> data;
  data->SetDimensions(image.width, image.height, 1);
  data->AllocateScalars(VTK_UNSIGNED_CHAR, 3);
  auto* dst = static_cast<std::uint8_t*>(data->GetScalarPointer());
  const std::size_t row = 3 * static_cast<std::size_t>(image.width);
  for (int y = 0; y < image.height; ++y)  // VTK's rows run bottom-up
    std::copy_n(image.rgb.data() + static_cast<std::size_t>(image.height - 1 - y) * row, row,
                dst + static_cast<std::size_t>(y) * row);
  vtkNew<vtkPNGWriter> writer;
  writer->WriteToMemoryOn();
  writer->SetInputData(data);
  writer->Write();
  vtkUnsignedCharArray* bytes = writer->GetResult();
  if (bytes == nullptr) throw std::runtime_error("PNG encoding failed");
  const auto* b = bytes->GetPointer(0);
  return {b, b + bytes->GetNumberOfValues()};
}

void writePng(const std::filesystem::path& path, const Image& image) {
  const std::vector<std::uint8_t> bytes = encodePng(image);
  std::ofstream out(path, std::ios::binary);
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  if (!out.flush()) throw std::runtime_error("cannot write " + path.string());
}

Image readPng(const std::filesystem::path& path) {
  vtkNew<vtkPNGReader> reader;
  if (!std::filesystem::exists(path) || reader->CanReadFile(path.c_str()) == 0)
    throw std::runtime_error(path.string() + ": not a readable PNG file");
  reader->SetFileName(path.c_str());
  reader->Update();
  vtkImageData* data = reader->GetOutput();
  int dims[3];
  data->GetDimensions(dims);
  const int comps = data->GetNumberOfScalarComponents();
  if (data->GetScalarType() != VTK_UNSIGNED_CHAR || comps < 3)
    throw std::runtime_error(path.string() + ": expected an 8-bit RGB(A) PNG");
  Image img;
  img.width = dims[0];
  img.height = dims[1];
  img.rgb.resize(3 * static_cast<std::size_t>(img.width) * static_cast<std::size_t>(img.height));
  const auto* src = static_cast<const std::uint8_t*>(data->GetScalarPointer());
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x)
      for (int c = 0; c < 3; ++c)
        img.rgb[(static_cast<std::size_t>(y) * img.width + x) * 3 + c] =
            src[(static_cast<std::size_t>(img.height - 1 - y) * img.width + x) * comps + c];
  return img;
}

ImageDiff compareImages(const Image& expected, const Image& actual, int channelTolerance) {
  ImageDiff d;
  d.sameSize = expected.width == actual.width && expected.height == actual.height;
  d.total = static_cast<std::size_t>(expected.width) * static_cast<std::size_t>(expected.height);
  if (!d.sameSize) {
    d.differing = d.total;
    return d;
  }
  d.diff = expected;
  for (std::size_t i = 0; i < d.total; ++i) {
    int worst = 0;
    for (int c = 0; c < 3; ++c)
      worst = std::max(worst, std::abs(int{expected.rgb[3 * i + c]} - int{actual.rgb[3 * i + c]}));
    d.maxChannelDiff = std::max(d.maxChannelDiff, worst);
    std::uint8_t* px = &d.diff.rgb[3 * i];
    if (worst > channelTolerance) {
      ++d.differing;
      px[0] = 255;
      px[1] = 0;
      px[2] = 0;
    } else {
      for (int c = 0; c < 3; ++c) px[c] = static_cast<std::uint8_t>(191 + px[c] / 4);
    }
  }
  return d;
}

}  // namespace sphx::scenes
