// SPDX-License-Identifier: BSD-3-Clause
// The only translation unit of ignav that includes ITK. No system Eigen here (see itk_adapter.hpp).
#include "itk_adapter.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <mutex>
#include <optional>
#include <type_traits>

#include <gdcmTrace.h>
#include <itkGDCMImageIO.h>
#include <itkImage.h>
#include <itkImageFileReader.h>
#include <itkImageFileWriter.h>
#include <itkImageSeriesReader.h>
#include <itkMetaImageIO.h>
#include <itkNiftiImageIO.h>
#include <itkNrrdImageIO.h>
#include <itkOutputWindow.h>

namespace ignav::io::itk_adapter {
namespace {

/// ITK reports warnings (a read that came out short, a header it half understood) through its
/// process-wide output window, which prints them on stderr and carries on. This one keeps them for
/// the call on this thread that caused them, which turns them into its error, and prints nothing.
class WarningCollector final : public itk::OutputWindow {
 public:
  using Self = WarningCollector;
  using Pointer = itk::SmartPointer<Self>;
  static Pointer New() {
    Pointer p = new Self;
    p->UnRegister();
    return p;
  }
  void DisplayText(const char* text) override {
    if (sink != nullptr) sink->emplace_back(text != nullptr ? text : "");
  }
  static thread_local std::vector<std::string>* sink;

 private:
  WarningCollector() = default;
};
thread_local std::vector<std::string>* WarningCollector::sink = nullptr;

/// Text from ITK, GDCM or NIfTI as one line: newlines folded, ITK's "file:line:" preamble kept short.
std::string one_line(std::string text) {
  for (char& c : text)
    if (c == '\n' || c == '\r' || c == '\t') c = ' ';
  std::string out;
  for (const char c : text)
    if (!(c == ' ' && (out.empty() || out.back() == ' '))) out += c;
  while (!out.empty() && out.back() == ' ') out.pop_back();
  // "ITK ERROR: GDCMImageIO(0x55...): Cannot read requested file": the object's address says nothing.
  if (const auto at = out.find("ITK ERROR: "); at != std::string::npos)
    if (const auto close = out.find("): ", at); close != std::string::npos) out.erase(at, close + 3 - at);
  return out;
}

/// Once per process: ITK's output window becomes the collector, and GDCM's trace is silenced. GDCM
/// prints a warning on stderr for every odd element of a damaged file (hundreds of lines); what it
/// could not read reaches us as ITK's exception, which becomes ignav's one line.
void quiet_third_party_output() {
  static std::once_flag done;
  std::call_once(done, [] {
    itk::OutputWindow::SetInstance(WarningCollector::New());
    gdcm::Trace::WarningOff();
    gdcm::Trace::ErrorOff();
    gdcm::Trace::DebugOff();
  });
}

/// While alive, ITK's warnings on this thread are collected instead of printed.
class CollectWarnings {
 public:
  CollectWarnings() {
    quiet_third_party_output();
    previous_ = WarningCollector::sink;
    WarningCollector::sink = &texts_;
  }
  ~CollectWarnings() { WarningCollector::sink = previous_; }
  CollectWarnings(const CollectWarnings&) = delete;
  CollectWarnings& operator=(const CollectWarnings&) = delete;
  /// An error made of the first warning, if there was one.
  [[nodiscard]] std::optional<Error> as_error(const std::string& what) const {
    if (texts_.empty()) return std::nullopt;
    return Error{Errc::io, what + " (ITK warned: " + one_line(texts_.front()) + ")"};
  }

 private:
  std::vector<std::string> texts_;
  std::vector<std::string>* previous_ = nullptr;
};

using FloatImage = itk::Image<float, 3>;

itk::ImageIOBase::Pointer make_io(FileFormat format) {
  switch (format) {
    case FileFormat::nrrd: return itk::NrrdImageIO::New().GetPointer();
    case FileFormat::metaimage: return itk::MetaImageIO::New().GetPointer();
    case FileFormat::nifti: return itk::NiftiImageIO::New().GetPointer();
  }
  return nullptr;
}

ScalarType scalar_type_of(itk::IOComponentEnum component) {
  using C = itk::IOComponentEnum;
  switch (component) {
    case C::UCHAR: return ScalarType::uint8;
    case C::CHAR: return ScalarType::int8;
    case C::USHORT: return ScalarType::uint16;
    case C::SHORT: return ScalarType::int16;
    case C::UINT: return ScalarType::uint32;
    case C::INT: return ScalarType::int32;
    case C::DOUBLE: return ScalarType::float64;
    default: return ScalarType::float32;
  }
}

PlainVolume from_itk(const FloatImage* image, ScalarType stored) {
  PlainVolume out;
  const auto region = image->GetLargestPossibleRegion();
  for (unsigned d = 0; d < 3; ++d) {
    out.dimensions[d] = region.GetSize()[d];
    out.spacing[d] = image->GetSpacing()[d];
    out.origin[d] = image->GetOrigin()[d];
    for (unsigned c = 0; c < 3; ++c) out.direction[d * 3 + c] = image->GetDirection()(d, c);
  }
  const std::size_t n = out.dimensions[0] * out.dimensions[1] * out.dimensions[2];
  out.voxels.assign(image->GetBufferPointer(), image->GetBufferPointer() + n);
  out.stored_type = stored;
  return out;
}

template <class Pixel, unsigned Dim = 3>
Result<void> write_typed(const std::string& path, itk::ImageIOBase* io, const PlainVolume& v, bool compress) {
  if constexpr (Dim == 3) {
    if (v.file_dimensions == 2) return write_typed<Pixel, 2>(path, io, v, compress);
  }
  using Image = itk::Image<Pixel, Dim>;
  auto image = Image::New();
  typename Image::RegionType region;
  typename Image::SpacingType spacing;
  typename Image::PointType origin;
  typename Image::DirectionType direction;
  for (unsigned d = 0; d < Dim; ++d) {
    region.SetSize(d, v.dimensions[d]);
    spacing[d] = v.spacing[d];
    origin[d] = v.origin[d];
    for (unsigned c = 0; c < Dim; ++c) direction(d, c) = v.direction[d * 3 + c];
  }
  image->SetRegions(region);
  image->SetSpacing(spacing);
  image->SetOrigin(origin);
  image->SetDirection(direction);
  image->Allocate();
  Pixel* buffer = image->GetBufferPointer();
  for (std::size_t i = 0; i < v.voxels.size(); ++i) {
    if constexpr (std::is_integral_v<Pixel>) {
      const double r = std::round(static_cast<double>(v.voxels[i]));
      buffer[i] = static_cast<Pixel>(std::clamp(r, static_cast<double>(std::numeric_limits<Pixel>::lowest()),
                                                static_cast<double>(std::numeric_limits<Pixel>::max())));
    } else {
      buffer[i] = static_cast<Pixel>(v.voxels[i]);
    }
  }
  auto writer = itk::ImageFileWriter<Image>::New();
  writer->SetImageIO(io);
  writer->SetFileName(path);
  writer->SetInput(image);
  writer->SetUseCompression(compress);
  const CollectWarnings warnings;
  try {
    writer->Update();
  } catch (const itk::ExceptionObject& e) {
    return fail(Errc::io, "ITK could not write the image: " + one_line(e.GetDescription()));
  }
  if (auto warned = warnings.as_error("the image could not be written whole")) return std::unexpected(*warned);
  return {};
}

}  // namespace

Result<PlainVolume> read_image(const std::string& path, FileFormat format) {
  const CollectWarnings warnings;
  auto io = make_io(format);
  try {
    if (!io->CanReadFile(path.c_str())) {
      return fail(Errc::io, "the file does not start like its extension says (wrong magic or unreadable header)");
    }
    io->SetFileName(path);
    io->ReadImageInformation();
    if (io->GetNumberOfDimensions() > 3 || io->GetNumberOfDimensions() < 2) {
      return fail(Errc::invalid_argument,
                  "expected a 2D or 3D image, got " + std::to_string(io->GetNumberOfDimensions()) + " dimensions");
    }
    if (io->GetNumberOfComponents() != 1) {
      return fail(Errc::invalid_argument, "expected a scalar image, got " +
                                              std::to_string(io->GetNumberOfComponents()) + " components per voxel");
    }
    const ScalarType stored = scalar_type_of(io->GetComponentType());
    auto reader = itk::ImageFileReader<FloatImage>::New();
    reader->SetImageIO(io);
    reader->SetFileName(path);
    reader->Update();
    if (auto warned = warnings.as_error("the image could not be read whole")) return std::unexpected(*warned);
    auto out = from_itk(reader->GetOutput(), stored);
    out.file_dimensions = io->GetNumberOfDimensions();
    return out;
  } catch (const itk::ExceptionObject& e) {
    return fail(Errc::io, "ITK could not read the image: " + one_line(e.GetDescription()));
  }
}

Result<void> write_image(const std::string& path, FileFormat format, const PlainVolume& volume, bool compress) {
  auto io = make_io(format);
  switch (volume.stored_type) {
    case ScalarType::uint8: return write_typed<unsigned char>(path, io, volume, compress);
    case ScalarType::int8: return write_typed<signed char>(path, io, volume, compress);
    case ScalarType::uint16: return write_typed<unsigned short>(path, io, volume, compress);
    case ScalarType::int16: return write_typed<short>(path, io, volume, compress);
    case ScalarType::uint32: return write_typed<unsigned int>(path, io, volume, compress);
    case ScalarType::int32: return write_typed<int>(path, io, volume, compress);
    case ScalarType::float32: return write_typed<float>(path, io, volume, compress);
    case ScalarType::float64: return write_typed<double>(path, io, volume, compress);
  }
  return fail(Errc::invalid_argument, "unknown voxel type");
}

bool is_dicom(const std::string& path) {
  quiet_third_party_output();
  auto io = itk::GDCMImageIO::New();
  try {
    return io->CanReadFile(path.c_str());
  } catch (const itk::ExceptionObject&) {
    return false;
  }
}

Result<DicomHeader> read_dicom_header(const std::string& path) {
  const CollectWarnings warnings;  // GDCM's own trace stays GDCM's; ITK's warnings are kept from stderr
  auto io = itk::GDCMImageIO::New();
  DicomHeader out;
  out.file = path;
  try {
    io->SetFileName(path);
    io->ReadImageInformation();
  } catch (const itk::ExceptionObject& e) {
    return fail(Errc::io, "GDCM could not read the DICOM header: " + one_line(e.GetDescription()));
  }
  std::string value;
  if (io->GetValueFromTag("0020|000e", value)) out.series_uid = value;
  // Leading/trailing padding is part of DICOM strings; strip it so UIDs compare equal.
  out.series_uid.erase(out.series_uid.find_last_not_of(" \0") + 1);
  if (!io->GetValueFromTag("0020|0032", value)) {
    return fail(Errc::invalid_argument, "the DICOM file has no ImagePositionPatient (0020,0032)");
  }
  for (unsigned d = 0; d < 3; ++d) out.position[d] = io->GetOrigin(d);
  const auto row = io->GetDirection(0);
  const auto col = io->GetDirection(1);
  for (unsigned d = 0; d < 3; ++d) {
    out.orientation[d] = row[d];
    out.orientation[3 + d] = col[d];
  }
  out.size = {static_cast<unsigned>(io->GetDimensions(0)), static_cast<unsigned>(io->GetDimensions(1))};
  out.pixel_spacing = {io->GetSpacing(0), io->GetSpacing(1)};
  return out;
}

Result<PlainVolume> read_dicom_series(const std::vector<std::string>& sorted_files) {
  const CollectWarnings warnings;
  auto io = itk::GDCMImageIO::New();
  auto reader = itk::ImageSeriesReader<FloatImage>::New();
  reader->SetImageIO(io);
  reader->SetFileNames(sorted_files);
  try {
    reader->Update();
  } catch (const itk::ExceptionObject& e) {
    return fail(Errc::io, "GDCM could not read the DICOM series: " + one_line(e.GetDescription()));
  }
  if (auto warned = warnings.as_error("the DICOM series could not be read whole")) return std::unexpected(*warned);
  return from_itk(reader->GetOutput(), scalar_type_of(io->GetComponentType()));
}

}  // namespace ignav::io::itk_adapter
