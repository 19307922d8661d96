// SPDX-License-Identifier: BSD-3-Clause
#include "itk_drr_peer.hpp"

#include <thread>

#include <itkEuler3DTransform.h>
#include <itkImage.h>
#include <itkImportImageFilter.h>
#include <itkRayCastInterpolateImageFunction.h>

namespace peers {

std::vector<float> itk_ray_cast_drr(const float* mu, const std::array<std::size_t, 3>& dimensions, const std::array<double, 3>& spacing,
                                    const std::array<double, 3>& source, const std::array<double, 3>& pixel_origin,
                                    const std::array<double, 3>& u, const std::array<double, 3>& v, const std::array<double, 2>& pixel_mm,
                                    const std::array<int, 2>& size, int threads) {
  using Image = itk::Image<float, 3>;
  auto import = itk::ImportImageFilter<float, 3>::New();
  itk::ImportImageFilter<float, 3>::SizeType region_size;
  double sp[3];
  for (unsigned d = 0; d < 3; ++d) {
    region_size[d] = dimensions[d];
    sp[d] = spacing[d];
  }
  itk::ImportImageFilter<float, 3>::RegionType region;
  region.SetSize(region_size);
  import->SetRegion(region);
  import->SetSpacing(sp);
  const double origin[3] = {0, 0, 0};
  import->SetOrigin(origin);
  import->SetImportPointer(const_cast<float*>(mu), dimensions[0] * dimensions[1] * dimensions[2], false);
  import->Update();
  Image::Pointer image = import->GetOutput();
  std::vector<float> out(static_cast<std::size_t>(size[0]) * static_cast<std::size_t>(size[1]), 0.0f);
  const auto work = [&](int first_row, int last_row) {
    using Interpolator = itk::RayCastInterpolateImageFunction<Image, double>;
    auto transform = itk::Euler3DTransform<double>::New();
    transform->SetIdentity();
    auto interpolator = Interpolator::New();
    interpolator->SetInputImage(image);
    interpolator->SetTransform(transform);
    interpolator->SetThreshold(0.0);
    Interpolator::InputPointType focal;
    for (unsigned d = 0; d < 3; ++d) focal[d] = source[d];
    interpolator->SetFocalPoint(focal);
    for (int row = first_row; row < last_row; ++row)
      for (int col = 0; col < size[0]; ++col) {
        Interpolator::PointType p;
        for (unsigned d = 0; d < 3; ++d) p[d] = pixel_origin[d] + col * pixel_mm[0] * u[d] + row * pixel_mm[1] * v[d];
        out[static_cast<std::size_t>(row) * static_cast<std::size_t>(size[0]) + static_cast<std::size_t>(col)] =
            static_cast<float>(interpolator->Evaluate(p));
      }
  };
  std::vector<std::thread> pool;
  const int n = std::max(1, threads);
  for (int t = 0; t < n; ++t) pool.emplace_back(work, size[1] * t / n, size[1] * (t + 1) / n);
  for (auto& t : pool) t.join();
  return out;
}

}  // namespace peers
