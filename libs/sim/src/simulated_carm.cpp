// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/sim/simulated_carm.hpp"

#include <cmath>
#include <random>

#include <fmt/format.h>
#include <opencv2/imgproc.hpp>

namespace ignav::sim {

namespace {
cv::Mat blurred(const cv::Mat& image, double sigma_px) {
  if (!(sigma_px > 0)) return image.clone();
  cv::Mat out;
  cv::GaussianBlur(image, out, cv::Size(0, 0), sigma_px, sigma_px, cv::BORDER_REPLICATE);
  return out;
}
}  // namespace

Result<std::vector<SimulatedShot>> simulate_radiographs(const xray::AttenuationVolume* ct, const Rigid3& T_carm_ct, std::span<const PlacedComponent> components,
                                                        std::span<const CarmView> views, const CarmExposure& e) {
  if (!(e.photons_per_pixel > 0) || !std::isfinite(e.photons_per_pixel))
    return fail(Errc::invalid_argument, fmt::format("the dose must be a positive count per pixel, not {}", e.photons_per_pixel));
  if (!(e.scatter_fraction >= 0) || !(e.scatter_sigma_mm > 0) || !(e.detector_blur_px >= 0) || !(e.electronic_noise >= 0) || !(e.gain > 0) ||
      !(e.saturation >= 0))
    return fail(Errc::invalid_argument, "the scatter fraction, the blur and the electronic noise must be 0 or more, the scatter's width and the gain positive");
  for (const auto& c : components)
    if (c.component == nullptr) return fail(Errc::invalid_argument, "a component to render is missing");
  std::vector<SimulatedShot> out;
  std::mt19937_64 rng(e.seed);
  for (const CarmView& view : views) {
    if (auto ok = check_view(view); !ok) return std::unexpected(ok.error());
    SimulatedShot shot;
    if (ct != nullptr) {
      auto drr = xray::render_drr(*ct, view, T_carm_ct);
      if (!drr) return std::unexpected(drr.error());
      shot.truth = std::move(*drr);
    } else {
      shot.truth = Radiograph{view.size_px[0], view.size_px[1],
                              std::vector<float>(static_cast<std::size_t>(view.size_px[0]) * static_cast<std::size_t>(view.size_px[1]), 0.0f)};
    }
    for (const auto& c : components) {
      auto r = xray::render_component(*c.component, view, c.T_carm_component);
      if (!r) return std::unexpected(r.error());
      for (std::size_t i = 0; i < r->values.size(); ++i) shot.truth.values[i] += r->values[i];
    }
    const int rows = view.size_px[1], columns = view.size_px[0];
    cv::Mat primary(rows, columns, CV_64F);
    for (int r = 0; r < rows; ++r)
      for (int c = 0; c < columns; ++c) primary.at<double>(r, c) = e.photons_per_pixel * std::exp(-static_cast<double>(shot.truth.at(c, r)));
    cv::Mat expected = primary;
    if (e.scatter_fraction > 0) expected = primary + e.scatter_fraction * blurred(primary, e.scatter_sigma_mm / view.pixel_mm.mean());
    cv::Mat counted(rows, columns, CV_64F);
    for (int r = 0; r < rows; ++r)
      for (int c = 0; c < columns; ++c) {
        const double mean = expected.at<double>(r, c);
        double n = mean;
        if (e.noise) n = mean > 0 ? static_cast<double>(std::poisson_distribution<long long>(mean)(rng)) : 0.0;
        counted.at<double>(r, c) = n;
      }
    cv::Mat signal = blurred(counted, e.detector_blur_px) * e.gain;
    std::normal_distribution<double> electronic(0.0, e.electronic_noise * e.gain);
    shot.radiograph = Radiograph{columns, rows, std::vector<float>(shot.truth.values.size())};
    const double flat = e.gain * e.photons_per_pixel;
    for (int r = 0; r < rows; ++r)
      for (int c = 0; c < columns; ++c) {
        double s = signal.at<double>(r, c);
        if (e.noise && e.electronic_noise > 0) s += electronic(rng);
        if (e.saturation > 0) s = std::min(s, e.saturation);
        // A pixel that counted nothing reads as a tenth of a photon: finite, and the darkest there is.
        s = std::max(s, 0.1 * e.gain);
        shot.radiograph.values[static_cast<std::size_t>(r) * static_cast<std::size_t>(columns) + static_cast<std::size_t>(c)] =
            static_cast<float>(-std::log(s / flat));
      }
    out.push_back(std::move(shot));
  }
  return out;
}

}  // namespace ignav::sim
