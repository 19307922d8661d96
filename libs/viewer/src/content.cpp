// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/viewer/content.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <vector>

#include <fmt/format.h>

#include "ignav/imaging/isosurface.hpp"
#include "ignav/io/volume_io.hpp"
#include "ignav/viewer/protocol.hpp"

namespace ignav::viewer {

Volume viewer_volume(const Volume& volume, std::size_t max_voxels) {
  if (volume.voxel_count() <= max_voxels || volume.dimensions[0] < 4 || volume.dimensions[1] < 4) return volume;
  // Halve the in-plane size (2 x 2 means) until it fits: slices keep their positions, voxel
  // centres move to the middle of each pair.
  Volume out = volume;
  while (out.voxel_count() > max_voxels && out.dimensions[0] >= 4 && out.dimensions[1] >= 4) {
    Volume half;
    half.dimensions = {out.dimensions[0] / 2, out.dimensions[1] / 2, out.dimensions[2]};
    half.spacing_mm = {out.spacing_mm.x() * 2, out.spacing_mm.y() * 2, out.spacing_mm.z()};
    half.direction = out.direction;
    half.origin_lps_mm = out.origin_lps_mm + out.direction * Eigen::Vector3d(0.5 * out.spacing_mm.x(), 0.5 * out.spacing_mm.y(), 0);
    half.stored_type = out.stored_type;
    half.voxels.resize(half.voxel_count());
    for (std::size_t k = 0; k < half.dimensions[2]; ++k)
      for (std::size_t j = 0; j < half.dimensions[1]; ++j)
        for (std::size_t i = 0; i < half.dimensions[0]; ++i)
          half.voxels[half.index(i, j, k)] = 0.25f * (out.at(2 * i, 2 * j, k) + out.at(2 * i + 1, 2 * j, k) + out.at(2 * i, 2 * j + 1, k) +
                                                      out.at(2 * i + 1, 2 * j + 1, k));
    out = std::move(half);
  }
  return out;
}

Result<ServedVolume> serve_volume(const Volume& full, const std::string& name, std::size_t max_voxels) {
  const Volume volume = viewer_volume(full, max_voxels);
  auto bytes = io::encode_nifti1(volume);
  if (!bytes) return std::unexpected(bytes.error());
  // A window from the voxels' spread (2nd to 99.8th percentile of a sample), so bone and plastic
  // both show at first sight; the page lets the user change it.
  // Voxels at the very minimum are padding (CT marks outside its field of view so) and are left out.
  const float floor = *std::min_element(volume.voxels.begin(), volume.voxels.end());
  const float ceiling = *std::max_element(volume.voxels.begin(), volume.voxels.end());
  std::vector<float> sample;
  const std::size_t step = std::max<std::size_t>(1, volume.voxels.size() / 200000);
  for (std::size_t i = 0; i < volume.voxels.size(); i += step)
    if (volume.voxels[i] > floor) sample.push_back(volume.voxels[i]);
  if (sample.empty()) sample.push_back(floor);
  std::sort(sample.begin(), sample.end());
  const double low = sample[static_cast<std::size_t>(0.01 * static_cast<double>(sample.size() - 1))];
  double high = sample[static_cast<std::size_t>(0.998 * static_cast<double>(sample.size() - 1))];
  if (high <= low) high = low + 1.0;
  ServedVolume served;
  served.nifti = std::make_shared<const std::string>(std::move(*bytes));
  served.description = {{"name", name},
                        {"url", "/api/volume.nii"},
                        {"dimensions", {volume.dimensions[0], volume.dimensions[1], volume.dimensions[2]}},
                        {"spacing_mm", {volume.spacing_mm.x(), volume.spacing_mm.y(), volume.spacing_mm.z()}},
                        {"origin_lps_mm", {volume.origin_lps_mm.x(), volume.origin_lps_mm.y(), volume.origin_lps_mm.z()}},
                        {"direction", {volume.direction(0, 0), volume.direction(0, 1), volume.direction(0, 2), volume.direction(1, 0),
                                       volume.direction(1, 1), volume.direction(1, 2), volume.direction(2, 0), volume.direction(2, 1),
                                       volume.direction(2, 2)}},
                        {"window", {{"min", low}, {"max", high}}},
                        {"range", {{"min", floor}, {"max", ceiling}}}};
  return served;
}

streaming::web::Response SurfaceServer::get(const std::string& query) {
  double threshold = -300;
  const auto at = query.find("threshold=");
  if (at != std::string::npos) {
    const std::string text = query.substr(at + 10, query.find('&', at) == std::string::npos ? std::string::npos : query.find('&', at) - at - 10);
    char* end = nullptr;
    threshold = std::strtod(text.c_str(), &end);
    if (text.empty() || end != text.c_str() + text.size() || !std::isfinite(threshold))
      return streaming::web::Response::error(400, fmt::format("threshold '{}' must be a number (HU)", text));
  }
  std::lock_guard lock(mutex_);
  if (!body_ || threshold != threshold_) {
    auto iso = imaging::isosurface(volume_, {.threshold = threshold, .max_voxels = 2'000'000});
    if (!iso) return streaming::web::Response::error(iso.error().code == Errc::not_found ? 404 : 400, iso.error().message);
    body_ = std::make_shared<const std::string>(encode_mesh(iso->mesh));
    threshold_ = threshold;
  }
  return streaming::web::Response::bytes(body_, "application/octet-stream");
}

}  // namespace ignav::viewer
