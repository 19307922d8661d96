// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/tasks/xray.hpp"

#include <algorithm>
#include <chrono>
#include <numeric>

#include <Eigen/Eigenvalues>
#include <fmt/format.h>
#include <opencv2/imgcodecs.hpp>

#include "ignav/core/rigid.hpp"
#include "ignav/io/carm_io.hpp"
#include "ignav/io/json_values.hpp"
#include "ignav/io/transform_io.hpp"
#include "ignav/io/volume_io.hpp"
#include "ignav/xray/metrics.hpp"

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

Result<Eigen::Vector3d> views_isocentre(const std::vector<CarmView>& views) {
  if (views.size() < 2) return fail(Errc::invalid_argument, "the isocentre needs at least 2 views: give --init");
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  for (const auto& v : views) {
    const Eigen::Vector3d centre = pixel_centre(v, 0.5 * (v.size_px[0] - 1), 0.5 * (v.size_px[1] - 1));
    const Eigen::Vector3d d = (centre - v.source_mm).normalized();
    const Eigen::Matrix3d P = Eigen::Matrix3d::Identity() - d * d.transpose();  // distance to the ray, squared: |P (x - s)|^2
    A += P;
    b += P * v.source_mm;
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(A);  // ascending
  if (!(eig.eigenvalues()(0) > 1e-6 * eig.eigenvalues()(2)))
    return fail(Errc::invalid_argument, "the views' central rays are parallel: no isocentre; give --init");
  return Eigen::Vector3d(A.ldlt().solve(b));
}

namespace {

/// The radiograph in grey (its 1st to 99th percentile) and the DRR's strong edges in green.
Result<void> write_overlay(const std::filesystem::path& file, const Radiograph& image, const Radiograph& drr) {
  std::vector<float> sorted = image.values;
  std::sort(sorted.begin(), sorted.end());
  const float lo = sorted[sorted.size() / 100], hi = std::max(lo + 1e-6f, sorted[sorted.size() * 99 / 100]);
  const auto g = xray::sobel(drr);
  std::vector<float> magnitude(drr.values.size());
  for (std::size_t i = 0; i < magnitude.size(); ++i) magnitude[i] = std::hypot(g.dx.values[i], g.dy.values[i]);
  std::vector<float> m_sorted = magnitude;
  std::nth_element(m_sorted.begin(), m_sorted.begin() + static_cast<std::ptrdiff_t>(m_sorted.size() * 95 / 100), m_sorted.end());
  const float edge = m_sorted[m_sorted.size() * 95 / 100];  // the strongest 5 % of the DRR's gradients
  cv::Mat out(image.rows, image.columns, CV_8UC3);
  for (int r = 0; r < image.rows; ++r)
    for (int c = 0; c < image.columns; ++c) {
      const std::size_t i = static_cast<std::size_t>(r) * static_cast<std::size_t>(image.columns) + static_cast<std::size_t>(c);
      const auto grey = static_cast<unsigned char>(std::clamp(255.0f * (1.0f - (image.values[i] - lo) / (hi - lo)), 0.0f, 255.0f));
      out.at<cv::Vec3b>(r, c) = edge > 0 && magnitude[i] > edge ? cv::Vec3b(0, 230, 0) : cv::Vec3b(grey, grey, grey);
    }
  if (!cv::imwrite(file.string(), out)) return fail(Errc::io, fmt::format("{}: could not write the overlay", file.string()));
  return {};
}

}  // namespace

Result<json> register_xray(const XrayRegistrationTaskOptions& o) {
  const auto start = std::chrono::steady_clock::now();
  auto views = io::read_carm_geometry(o.geometry);
  if (!views) return std::unexpected(views.error());
  std::vector<xray::XrayView> xviews;
  for (const auto& v : *views) {
    if (v.image.empty()) return fail(Errc::invalid_argument, fmt::format("{}: view '{}' names no image", o.geometry.string(), v.name));
    auto image = io::read_radiograph(io::view_image_path(o.geometry, v));
    if (!image) return std::unexpected(image.error());
    xviews.push_back({v, std::move(*image)});
  }
  auto ct = io::read_volume(o.ct);
  if (!ct) return std::unexpected(ct.error());
  auto mu = xray::attenuation(*ct, o.mu_water_per_mm);
  if (!mu) return std::unexpected(mu.error());
  Rigid3 T_start = Rigid3::Identity();
  json report;
  if (!o.init.empty()) {
    auto matrices = io::read_matrices(o.init);
    if (!matrices) return std::unexpected(matrices.error());
    if (matrices->size() != 1) return fail(Errc::invalid_argument, fmt::format("{}: expected one 4x4 T_carm_ct, found {}", o.init.string(), matrices->size()));
    auto T = to_rigid(matrices->front());
    if (!T) return fail(T.error(), fmt::format("{}: T_carm_ct ", o.init.string()));
    T_start = *T;
  } else {
    auto iso = views_isocentre(*views);
    if (!iso) return std::unexpected(iso.error());
    T_start.translation() = *iso - ct->centre_lps_mm();
    report["isocentre_mm"] = io::json_xyz(*iso);
  }
  auto r = xray::register_3d2d(*mu, xviews, T_start, o.registration);
  if (!r) return std::unexpected(r.error());
  std::error_code ec;
  std::filesystem::create_directories(o.out, ec);
  if (ec) return fail(Errc::io, fmt::format("{}: cannot create the folder: {}", o.out.string(), ec.message()));
  if (auto ok = io::write_matrices(o.out / "T_carm_ct.txt", {r->T_carm_ct.matrix()}); !ok) return std::unexpected(ok.error());
  json per_view = json::array(), overlays = json::array();
  for (std::size_t i = 0; i < xviews.size(); ++i) {
    auto drr = xray::render_drr(*mu, xviews[i].view, r->T_carm_ct);
    if (!drr) return std::unexpected(drr.error());
    const auto file = o.out / (xviews[i].view.name + "_overlay.png");
    if (auto ok = write_overlay(file, xviews[i].image, *drr); !ok) return std::unexpected(ok.error());
    per_view.push_back({{"name", xviews[i].view.name}, {"value", r->similarity_per_view[i]}});
    overlays.push_back(file.string());
  }
  report.update(json{{"T_carm_ct", io::to_json_row_major(r->T_carm_ct.matrix())},
                     {"T_start", io::to_json_row_major(T_start.matrix())},
                     {"metric", std::string(xray::to_string(o.registration.metric))},
                     {"similarity", {{"views", per_view}, {"mean", r->similarity}}},
                     {"evaluations", r->evaluations},
                     {"overlays", overlays},
                     {"transform", (o.out / "T_carm_ct.txt").string()},
                     {"seconds", std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count()}});
  return report;
}

}  // namespace ignav::tasks
