// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/experiments/xray_eval.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>

#include <fmt/format.h>

#include "ignav/core/rigid.hpp"
#include "plot.hpp"
#include "report.hpp"

namespace ignav::experiments {

using nlohmann::json;

namespace {

/// The mean distance between where two poses put the plan's trajectories' points.
double mean_target_error(const Plan& plan, const Rigid3& a, const Rigid3& b) {
  double sum = 0;
  int n = 0;
  for (const auto& t : plan.trajectories)
    for (const auto& p : {t.entry_lps_mm, t.target_lps_mm}) {
      sum += (a * p - b * p).norm();
      ++n;
    }
  return n == 0 ? 0.0 : sum / n;
}


}  // namespace

Result<json> run_xray_capture_range(const XrayCaptureOptions& o) {
  const auto start = std::chrono::steady_clock::now();
  if (o.trials < 1) return fail(Errc::invalid_argument, fmt::format("trials must be 1 or more, not {}", o.trials));
  if (o.offsets_mm.empty() || std::any_of(o.offsets_mm.begin(), o.offsets_mm.end(), [](double x) { return !(x >= 0) || !std::isfinite(x); }))
    return fail(Errc::invalid_argument, "the offsets must be a list of distances of 0 mm or more");
  if (o.view_angles_deg.empty()) return fail(Errc::invalid_argument, "no views");
  auto phantom = sim::spine_phantom(o.phantom);
  if (!phantom) return std::unexpected(phantom.error());
  auto mu = xray::attenuation(phantom->ct);
  if (!mu) return std::unexpected(mu.error());
  // The truth: the CT's centre at the isocentre, turned a little.
  Rigid3 truth = Rigid3::Identity();
  truth.linear() = so3_exp(Eigen::Vector3d(0.02, -0.03, 0.04));
  const Eigen::Vector3d centre = phantom->ct.centre_lps_mm();
  truth.translation() = -(truth.linear() * centre);
  std::vector<CarmView> views;
  for (const double a : o.view_angles_deg) views.push_back(standard_view(fmt::format("{:g}", a), a, o.geometry));
  auto shots = sim::simulate_radiographs(&*mu, truth, {}, views, o.exposure);
  if (!shots) return std::unexpected(shots.error());
  std::vector<xray::XrayView> xviews;
  for (std::size_t i = 0; i < views.size(); ++i) xviews.push_back({views[i], (*shots)[i].radiograph});

  std::mt19937 rng(o.seed);
  json rows = json::array();
  std::vector<double> xs, rates;
  double capture = -1;
  bool all_so_far = true;
  const int total = static_cast<int>(o.offsets_mm.size()) * o.trials;
  int done = 0;
  for (const double offset : o.offsets_mm) {
    int successes = 0;
    std::vector<double> errors;
    for (int t = 0; t < o.trials; ++t) {
      // The start: the truth moved and turned about the CT's centre.
      const Rigid3 start_pose = detail::perturbed(truth, centre, offset, offset * o.deg_per_mm, rng);
      xray::Registration3d2dOptions ro = o.registration;
      ro.seed = o.seed + static_cast<std::uint32_t>(done) * 7919u;
      ro.progress = {};
      auto r = xray::register_3d2d(*mu, xviews, start_pose, ro);
      const double e = r ? mean_target_error(phantom->plan, r->T_carm_ct, truth) : std::numeric_limits<double>::infinity();
      errors.push_back(e);
      if (e < o.success_mm) ++successes;
      ++done;
      if (o.progress) o.progress(static_cast<double>(done) / total);
    }
    std::vector<double> sorted = errors;
    std::sort(sorted.begin(), sorted.end());
    const double median = sorted[sorted.size() / 2];
    const double rate = static_cast<double>(successes) / o.trials;
    all_so_far = all_so_far && successes == o.trials;
    if (all_so_far) capture = offset;
    rows.push_back({{"offset_mm", offset},
                    {"offset_deg", offset * o.deg_per_mm},
                    {"trials", o.trials},
                    {"successes", successes},
                    {"success_rate", rate},
                    {"mtre_mm", {{"median", median}, {"max", sorted.back()}}}});
    xs.push_back(offset);
    rates.push_back(rate);
  }
  if (!o.plot.empty()) {
    detail::LinePlot p;
    p.title = fmt::format("3D-2D capture range: {} views of {}x{}, success = mTRE < {:g} mm", views.size(), o.geometry.size_px[0], o.geometry.size_px[1],
                          o.success_mm);
    p.x_label = fmt::format("initial offset (mm; and mm x {:g} degrees)", o.deg_per_mm);
    p.y_label = "success rate";
    p.x_ticks = xs;
    p.y_max = 1.0;
    if (auto ok = detail::write_line_plot(o.plot, p, {{"success rate", {200, 60, 30}, xs, rates, true}}); !ok) return std::unexpected(ok.error());
  }
  return json{{"rows", rows},
              {"views", o.view_angles_deg},
              {"size_px", o.geometry.size_px},
              {"success_mm", o.success_mm},
              {"capture_mm", capture},
              {"plot", o.plot.string()},
              {"seconds", std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count()}};
}

}  // namespace ignav::experiments
