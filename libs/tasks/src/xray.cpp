// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/tasks/xray.hpp"

#include <algorithm>
#include <chrono>
#include <numeric>

#include <fmt/format.h>

#include "ignav/core/rigid.hpp"
#include "ignav/io/carm_io.hpp"
#include "ignav/io/transform_io.hpp"
#include "ignav/io/volume_io.hpp"

namespace ignav::tasks {

using nlohmann::json;

Result<json> render_drrs(const DrrTaskOptions& o) {
  const auto start = std::chrono::steady_clock::now();
  auto views = io::read_carm_geometry(o.geometry);
  if (!views) return std::unexpected(views.error());
  auto matrices = io::read_matrices(o.pose);
  if (!matrices) return std::unexpected(matrices.error());
  if (matrices->size() != 1) return fail(Errc::invalid_argument, fmt::format("{}: expected one 4x4 T_carm_ct, found {}", o.pose.string(), matrices->size()));
  auto T = to_rigid(matrices->front());
  if (!T) return fail(T.error(), fmt::format("{}: T_carm_ct ", o.pose.string()));
  auto ct = io::read_volume(o.ct);
  if (!ct) return std::unexpected(ct.error());
  auto mu = xray::attenuation(*ct, o.mu_water_per_mm);
  if (!mu) return std::unexpected(mu.error());
  for (const auto& v : *views)
    if (!xray::view_sees_volume(*mu, v, *T))
      return fail(Errc::invalid_argument, fmt::format("view '{}' misses the CT where {} puts it: no ray meets the volume", v.name, o.pose.string()));
  std::error_code ec;
  std::filesystem::create_directories(o.out, ec);
  if (ec) return fail(Errc::io, fmt::format("{}: cannot create the folder: {}", o.out.string(), ec.message()));
  json rows = json::array();
  std::vector<CarmView> written = *views;
  for (std::size_t i = 0; i < views->size(); ++i) {
    const auto& v = (*views)[i];
    const auto t0 = std::chrono::steady_clock::now();
    auto drr = xray::render_drr(*mu, v, *T, o.drr);
    if (!drr) return std::unexpected(drr.error());
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const auto file = o.out / (v.name + ".nrrd");
    if (auto ok = io::write_radiograph(file, *drr, v.pixel_mm); !ok) return std::unexpected(ok.error());
    written[i].image = file.filename().string();
    const double sum = std::accumulate(drr->values.begin(), drr->values.end(), 0.0);
    rows.push_back({{"name", v.name},
                    {"file", file.string()},
                    {"columns", drr->columns},
                    {"rows", drr->rows},
                    {"max", *std::max_element(drr->values.begin(), drr->values.end())},
                    {"mean", sum / static_cast<double>(drr->values.size())},
                    {"seconds", seconds}});
    if (o.progress) o.progress(static_cast<double>(i + 1) / static_cast<double>(views->size()));
  }
  const auto geometry = o.out / "geometry.json";
  if (auto ok = io::write_carm_geometry(geometry, written); !ok) return std::unexpected(ok.error());
  return json{{"views", rows},
              {"geometry", geometry.string()},
              {"seconds", std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count()}};
}

}  // namespace ignav::tasks
