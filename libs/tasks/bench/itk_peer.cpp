// SPDX-License-Identifier: BSD-3-Clause
#include "itk_peer.hpp"

#include <itkBinaryThresholdImageFilter.h>
#include <itkConnectedComponentImageFilter.h>
#include <itkImportImageFilter.h>
#include <itkLabelImageToShapeLabelMapFilter.h>
#include <itkMultiThreaderBase.h>
#include <itkRelabelComponentImageFilter.h>

namespace peers {

std::vector<std::array<double, 3>> itk_bead_centroids(const float* voxels, const std::array<std::size_t, 3>& dimensions,
                                                     const std::array<double, 3>& spacing, float threshold_hu, std::size_t min_voxels,
                                                     std::size_t max_voxels) {
  using Image = itk::Image<float, 3>;
  using Mask = itk::Image<unsigned char, 3>;
  using Labels = itk::Image<unsigned int, 3>;
  itk::MultiThreaderBase::SetGlobalDefaultNumberOfThreads(1);
  auto import = itk::ImportImageFilter<float, 3>::New();
  itk::ImportImageFilter<float, 3>::SizeType size;
  for (unsigned a = 0; a < 3; ++a) size[a] = dimensions[a];
  import->SetRegion(itk::ImportImageFilter<float, 3>::RegionType(size));
  import->SetSpacing(spacing.data());
  import->SetImportPointer(const_cast<float*>(voxels), dimensions[0] * dimensions[1] * dimensions[2], false);
  auto threshold = itk::BinaryThresholdImageFilter<Image, Mask>::New();
  threshold->SetInput(import->GetOutput());
  threshold->SetLowerThreshold(threshold_hu);
  threshold->SetInsideValue(1);
  threshold->SetOutsideValue(0);
  auto components = itk::ConnectedComponentImageFilter<Mask, Labels>::New();
  components->SetInput(threshold->GetOutput());
  components->FullyConnectedOn();
  auto relabel = itk::RelabelComponentImageFilter<Labels, Labels>::New();
  relabel->SetInput(components->GetOutput());
  relabel->SetMinimumObjectSize(min_voxels);
  auto shapes = itk::LabelImageToShapeLabelMapFilter<Labels>::New();
  shapes->SetInput(relabel->GetOutput());
  shapes->Update();
  std::vector<std::array<double, 3>> out;
  const auto* map = shapes->GetOutput();
  for (unsigned n = 0; n < map->GetNumberOfLabelObjects(); ++n) {
    const auto* object = map->GetNthLabelObject(n);
    if (object->GetNumberOfPixels() > max_voxels) continue;
    const auto c = object->GetCentroid();
    out.push_back({c[0] / spacing[0], c[1] / spacing[1], c[2] / spacing[2]});
  }
  return out;
}

}  // namespace peers
