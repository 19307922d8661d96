// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/tasks/laser.hpp"

#include <cmath>
#include <optional>

#include <fmt/format.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>

#include "ignav/calibration/camera_calibration.hpp"
#include "ignav/core/rigid.hpp"
#include "ignav/io/camera_io.hpp"
#include "ignav/io/file_list.hpp"
#include "ignav/io/json_values.hpp"
#include "ignav/io/point_set_io.hpp"
#include "ignav/tasks/calibrate.hpp"
#include "ignav/tasks/options.hpp"

namespace ignav::tasks {

using nlohmann::json;

namespace {

/// The board's pose from its view through a known camera (iterative PnP).
Result<Rigid3> board_pose(const calibration::CalibrationView& v, const Eigen::Matrix3d& K, const std::vector<double>& distortion) {
  std::vector<cv::Point3d> object;
  std::vector<cv::Point2d> image;
  for (std::size_t i = 0; i < v.pixels.size(); ++i) {
    object.emplace_back(v.p_board_mm[i].x(), v.p_board_mm[i].y(), v.p_board_mm[i].z());
    image.emplace_back(v.pixels[i].x(), v.pixels[i].y());
  }
  cv::Mat Kc(3, 3, CV_64F), D(1, static_cast<int>(distortion.size()), CV_64F), rvec, tvec;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) Kc.at<double>(r, c) = K(r, c);
  for (std::size_t i = 0; i < distortion.size(); ++i) D.at<double>(0, static_cast<int>(i)) = distortion[i];
  if (!cv::solvePnP(object, image, Kc, D, rvec, tvec, false, cv::SOLVEPNP_ITERATIVE))
    return fail(Errc::ill_conditioned, fmt::format("{}: the board's pose could not be solved", v.name));
  cv::Mat R;
  cv::Rodrigues(rvec, R);
  Rigid3 T = Rigid3::Identity();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) T.linear()(r, c) = R.at<double>(r, c);
    T.translation()(r) = tvec.at<double>(r);
  }
  return T;
}

}  // namespace

Result<json> calibrate_laser_plane_images(const LaserPlaneTaskOptions& o) {
  auto board = parse_board(o.board);
  if (!board) return std::unexpected(board.error());
  if (board->check) return fail(Errc::invalid_argument, "--board check is the check pattern, not a calibration board");
  if (!(o.spacing_mm > 0) || !std::isfinite(o.spacing_mm)) return fail(Errc::invalid_argument, fmt::format("--spacing-mm {} must be a positive length", o.spacing_mm));
  auto boards = io::list_files(o.images, "--images");
  if (!boards) return std::unexpected(boards.error());
  auto lasers = io::list_files(o.laser_images, "--laser-images");
  if (!lasers) return std::unexpected(lasers.error());
  if (boards->size() != lasers->size())
    return fail(Errc::invalid_argument, fmt::format("--images matches {} files and --laser-images {}: they are paired in order, one laser image per board image",
                                                    boards->size(), lasers->size()));
  // The boards, laser off.
  std::vector<std::optional<calibration::CalibrationView>> found(boards->size());
  std::vector<cv::Mat> off(boards->size());
  std::vector<std::string> refused(boards->size());
  int width = 0, height = 0;
  for (std::size_t i = 0; i < boards->size(); ++i) {
    if (o.progress) o.progress(0.5 * static_cast<double>(i) / static_cast<double>(boards->size()));
    off[i] = cv::imread((*boards)[i], cv::IMREAD_GRAYSCALE);
    if (off[i].empty()) {
      refused[i] = "not a readable image";
      continue;
    }
    if (width == 0) width = off[i].cols, height = off[i].rows;
    if (off[i].cols != width || off[i].rows != height) {
      refused[i] = fmt::format("{}x{} px, but the first image is {}x{}", off[i].cols, off[i].rows, width, height);
      continue;
    }
    auto seen = detect_board_view(off[i], *board, o.spacing_mm, (*boards)[i]);
    if (!seen) {
      refused[i] = seen.error().message;
      continue;
    }
    found[i] = std::move(*seen);
  }
  const auto refusals = [&] {
    std::string why;
    for (std::size_t i = 0; i < refused.size(); ++i)
      if (!refused[i].empty()) why += fmt::format("; {}: {}", (*boards)[i], refused[i]);
    return why;
  };
  // The camera: from the file, or calibrated on the boards found.
  Eigen::Matrix3d K;
  std::vector<double> distortion;
  json rms = nullptr;
  std::vector<std::optional<Rigid3>> poses(boards->size());
  if (!o.intrinsics.empty()) {
    auto intrinsics = io::read_camera_intrinsics(o.intrinsics);
    if (!intrinsics) return std::unexpected(intrinsics.error());
    if (width != 0 && (intrinsics->image_width != width || intrinsics->image_height != height))
      return fail(Errc::invalid_argument, fmt::format("{} is for {}x{} images; these are {}x{}", o.intrinsics.string(), intrinsics->image_width,
                                                      intrinsics->image_height, width, height));
    K = intrinsics->K;
    distortion = intrinsics->distortion;
    if (intrinsics->rms_px) rms = *intrinsics->rms_px;
    for (std::size_t i = 0; i < found.size(); ++i)
      if (found[i]) {
        auto T = board_pose(*found[i], K, distortion);
        if (T) poses[i] = *T;
        else refused[i] = T.error().message;
      }
  } else {
    std::vector<calibration::CalibrationView> views;
    std::vector<std::size_t> index;
    for (std::size_t i = 0; i < found.size(); ++i)
      if (found[i]) views.push_back(*found[i]), index.push_back(i);
    auto camera = calibration::calibrate_camera(views, width, height);
    if (!camera) return fail(camera.error(), fmt::format("the camera, from {} of {} board images{}: ", views.size(), boards->size(), refusals()));
    K = camera->K;
    distortion = camera->distortion;
    rms = camera->rms_px;
    for (std::size_t k = 0; k < index.size(); ++k) poses[index[k]] = camera->T_camera_board[k];
  }
  // The stripes, laser on against laser off.
  std::vector<laser::LaserView> views;
  std::vector<std::size_t> pair_of;
  for (std::size_t i = 0; i < boards->size(); ++i) {
    if (o.progress) o.progress(0.5 + 0.5 * static_cast<double>(i) / static_cast<double>(boards->size()));
    if (!poses[i]) continue;
    const cv::Mat on = cv::imread((*lasers)[i], cv::IMREAD_GRAYSCALE);
    if (on.empty() || on.size() != off[i].size()) {
      refused[i] = on.empty() ? fmt::format("{} is not a readable image", (*lasers)[i]) : fmt::format("{} is not the board image's size", (*lasers)[i]);
      continue;
    }
    auto stripe = laser::extract_stripe(on, off[i], o.stripe);
    if (!stripe) {
      refused[i] = fmt::format("{}: {}", (*lasers)[i], stripe.error().message);
      continue;
    }
    laser::LaserView v;
    v.name = (*lasers)[i];
    v.T_camera_board = *poses[i];
    for (const auto& p : stripe->points) v.stripe_px.push_back(p.pixel);
    // The board's area: its points' box and one spacing around it (a circle grid's margin).
    Eigen::Vector2d lo = found[i]->p_board_mm.front().head<2>(), hi = lo;
    for (const auto& p : found[i]->p_board_mm) lo = lo.cwiseMin(p.head<2>()), hi = hi.cwiseMax(p.head<2>());
    v.board_min_mm = lo - Eigen::Vector2d::Constant(o.spacing_mm);
    v.board_max_mm = hi + Eigen::Vector2d::Constant(o.spacing_mm);
    views.push_back(std::move(v));
    pair_of.push_back(i);
  }
  if (o.progress) o.progress(1.0);
  laser::CameraModel model{K, distortion};
  if (views.size() < o.plane.min_views)
    return fail(Errc::ill_conditioned, fmt::format("{} of {} pairs give a board pose and a stripe; at least {} are needed{}", views.size(), boards->size(),
                                                   o.plane.min_views, refusals()));
  auto plane = laser::calibrate_laser_plane(model, views, o.plane);
  if (!plane) return fail(plane.error(), fmt::format("the light plane{}: ", refusals()));
  json used = json::array(), per_pair = json::array();
  for (std::size_t k = 0; k < plane->views.size(); ++k) {
    const auto& r = plane->views[k];
    if (r.refused.empty()) used.push_back(r.name);
    else refused[pair_of[k]] = r.refused;
  }
  for (std::size_t i = 0; i < boards->size(); ++i) {
    json row{{"board_image", (*boards)[i]}, {"laser_image", (*lasers)[i]}, {"refused", refused[i]}};
    for (std::size_t k = 0; k < pair_of.size(); ++k)
      if (pair_of[k] == i) {
        const auto& r = plane->views[k];
        row.update(json{{"stripe_points", r.stripe_points}, {"on_board", r.on_board}, {"inliers", r.inliers}, {"rms_mm", r.rms_mm}});
      }
    per_pair.push_back(row);
  }
  const auto& fit = plane->fit;
  json report{{"fx", K(0, 0)},
              {"fy", K(1, 1)},
              {"cx", K(0, 2)},
              {"cy", K(1, 2)},
              {"distortion", distortion},
              {"rms_px", rms},
              {"image_size", {width, height}},
              {"camera", o.intrinsics.empty() ? std::string("calibrated") : o.intrinsics.string()},
              {"views_used", used},
              {"views", per_pair},
              {"plane_camera", {{"normal", io::json_xyz(fit.plane.normal)}, {"d_mm", fit.plane.d_mm}}},
              {"plane_rms_mm", fit.rms_mm},
              {"sigma_normal_deg", fit.sigma_normal_deg},
              {"sigma_d_mm", fit.sigma_d_mm},
              {"stripe_points", fit.inliers},
              {"outliers", fit.outliers},
              {"board_tilt_deg", plane->board_tilt_deg},
              {"calibration", o.out.string()}};
  if (!o.out.empty()) {
    json file{{"generator", "ignav calibrate laser-plane"},
              {"frame", "Camera (OpenCV: x right, y down, z forward), mm"},
              {"camera", {{"image_size", {width, height}}, {"K", {K(0, 0), K(0, 1), K(0, 2), K(1, 0), K(1, 1), K(1, 2), K(2, 0), K(2, 1), K(2, 2)}}, {"distortion", distortion}}},
              {"plane_camera", report["plane_camera"]},
              {"plane_rms_mm", fit.rms_mm},
              {"sigma_normal_deg", fit.sigma_normal_deg},
              {"sigma_d_mm", fit.sigma_d_mm}};
    if (auto ok = io::write_json_file(o.out, file); !ok) return std::unexpected(ok.error());
  }
  return report;
}

Result<LaserCalibration> read_laser_calibration(const std::filesystem::path& file) {
  auto doc = io::read_json_file(file);
  if (!doc) return std::unexpected(doc.error());
  const auto bad = [&](std::string_view key, std::string_view expected) {
    return fail(Errc::invalid_argument, fmt::format("{}: \"{}\" must be {}", file.string(), key, expected));
  };
  const auto numbers = [](const json& j, std::size_t n) {
    if (!j.is_array() || j.size() != n) return false;
    for (const auto& v : j)
      if (!v.is_number() || !std::isfinite(v.get<double>())) return false;
    return true;
  };
  const json& d = *doc;
  if (!d.is_object() || !d.contains("camera") || !d["camera"].is_object()) return bad("camera", "an object with image_size, K and distortion");
  const json& c = d["camera"];
  if (!c.contains("image_size") || !numbers(c["image_size"], 2) || !(c["image_size"][0].get<double>() >= 1) || !(c["image_size"][1].get<double>() >= 1))
    return bad("camera.image_size", "[width, height] in pixels");
  if (!c.contains("K") || !numbers(c["K"], 9)) return bad("camera.K", "9 finite numbers, row by row");
  if (!c.contains("distortion") || !c["distortion"].is_array()) return bad("camera.distortion", "a list of OpenCV's coefficients");
  if (!d.contains("plane_camera") || !d["plane_camera"].is_object() || !d["plane_camera"].contains("normal") || !numbers(d["plane_camera"]["normal"], 3) ||
      !d["plane_camera"].contains("d_mm") || !d["plane_camera"]["d_mm"].is_number() || !std::isfinite(d["plane_camera"]["d_mm"].get<double>()))
    return bad("plane_camera", "{\"normal\": [x, y, z], \"d_mm\": d}");
  LaserCalibration out;
  out.image_width = c["image_size"][0].get<int>();
  out.image_height = c["image_size"][1].get<int>();
  for (int i = 0; i < 9; ++i) out.camera.K(i / 3, i % 3) = c["K"][static_cast<std::size_t>(i)].get<double>();
  for (const auto& v : c["distortion"]) {
    if (!v.is_number() || !std::isfinite(v.get<double>())) return bad("camera.distortion", "finite numbers");
    out.camera.distortion.push_back(v.get<double>());
  }
  const auto& n = d["plane_camera"]["normal"];
  out.plane_camera.normal = Eigen::Vector3d(n[0].get<double>(), n[1].get<double>(), n[2].get<double>());
  if (std::abs(out.plane_camera.normal.norm() - 1) > 1e-6) return bad("plane_camera.normal", "a unit vector");
  out.plane_camera.d_mm = d["plane_camera"]["d_mm"].get<double>();
  // The camera's own checks (K's shape, the distortion's length), by asking for one ray.
  const std::vector<Eigen::Vector2d> centre{Eigen::Vector2d(out.camera.K(0, 2), out.camera.K(1, 2))};
  if (auto ray = laser::pixel_rays(out.camera, centre); !ray) return fail(ray.error(), fmt::format("{}: ", file.string()));
  return out;
}

Result<json> laser_profile(const LaserProfileOptions& o) {
  auto cal = read_laser_calibration(o.calibration);
  if (!cal) return std::unexpected(cal.error());
  const auto load = [&](const std::filesystem::path& path) -> Result<cv::Mat> {
    cv::Mat m = cv::imread(path.string(), cv::IMREAD_ANYDEPTH | cv::IMREAD_GRAYSCALE);
    if (m.empty()) return fail(Errc::io, fmt::format("{}: not a readable image", path.string()));
    if (m.cols != cal->image_width || m.rows != cal->image_height)
      return fail(Errc::invalid_argument, fmt::format("{} is {}x{} px; the calibration {} is for {}x{}", path.string(), m.cols, m.rows, o.calibration.string(),
                                                      cal->image_width, cal->image_height));
    return m;
  };
  auto image = load(o.image);
  if (!image) return std::unexpected(image.error());
  cv::Mat background;
  if (!o.background.empty()) {
    auto b = load(o.background);
    if (!b) return std::unexpected(b.error());
    background = *b;
  }
  auto stripe = laser::extract_stripe(*image, background, o.stripe);
  if (!stripe) return fail(stripe.error(), fmt::format("{}: ", o.image.string()));
  std::vector<Eigen::Vector2d> px;
  std::size_t saturated = 0;
  for (const auto& p : stripe->points) px.push_back(p.pixel), saturated += p.saturated ? 1 : 0;
  auto points = laser::triangulate(cal->camera, cal->plane_camera, px);
  if (!points) return std::unexpected(points.error());
  double zmin = 0, zmax = 0;
  for (std::size_t i = 0; i < points->points.size(); ++i) {
    const double z = points->points[i].z();
    zmin = i == 0 ? z : std::min(zmin, z);
    zmax = i == 0 ? z : std::max(zmax, z);
  }
  if (!o.out.empty())
    if (auto ok = io::write_xyz(o.out, points->points); !ok) return std::unexpected(ok.error());
  return json{{"points", points->points.size()},
              {"columns_searched", stripe->columns_searched},
              {"weak", stripe->weak},
              {"wide", stripe->wide},
              {"double_peaks", stripe->double_peaks},
              {"edges", stripe->edges},
              {"saturated", saturated},
              {"missed", points->missed},
              {"depth_mm", {{"min", zmin}, {"max", zmax}}},
              {"output", o.out.string()}};
}

}  // namespace ignav::tasks
