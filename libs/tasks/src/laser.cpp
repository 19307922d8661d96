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
    if (!camera) {
      std::string why;
      for (std::size_t i = 0; i < refused.size(); ++i)
        if (!refused[i].empty()) why += fmt::format("; {}: {}", (*boards)[i], refused[i]);
      return fail(camera.error(), fmt::format("the camera, from {} of {} board images{}: ", views.size(), boards->size(), why));
    }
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
  const auto refusals = [&] {
    std::string why;
    for (std::size_t i = 0; i < refused.size(); ++i)
      if (!refused[i].empty()) why += fmt::format("; {}: {}", (*boards)[i], refused[i]);
    return why;
  };
  if (views.size() < o.plane.min_views)
    return fail(Errc::ill_conditioned, fmt::format("{} of {} pairs give a board pose and a stripe; at least {} are needed{}", views.size(), boards->size(),
                                                   o.plane.min_views, refusals()));
  auto plane = laser::calibrate_laser_plane(model, views, o.plane);
  if (!plane) return fail(plane.error(), fmt::format("{}{}: ", "the light plane", refusals()));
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

}  // namespace ignav::tasks
