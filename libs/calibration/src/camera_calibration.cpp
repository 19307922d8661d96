// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/calibration/camera_calibration.hpp"

#include <cmath>

#include <fmt/format.h>
#include <opencv2/calib3d.hpp>

#include "ignav/core/rigid.hpp"

namespace ignav::calibration {

Result<CameraCalibration> calibrate_camera(std::span<const CalibrationView> views, int image_width, int image_height,
                                           const CameraCalibrationOptions& options) {
  if (image_width <= 0 || image_height <= 0) {
    return fail(Errc::invalid_argument, fmt::format("image size {}x{} px must be positive", image_width, image_height));
  }
  if (views.size() < options.min_views) {
    return fail(Errc::invalid_argument, fmt::format("camera calibration needs at least {} views, got {}", options.min_views,
                                                    views.size()));
  }
  if (options.distortion_terms != 4 && options.distortion_terms != 5 && options.distortion_terms != 8) {
    return fail(Errc::invalid_argument, fmt::format("distortion_terms {} must be 4, 5 or 8", options.distortion_terms));
  }
  std::vector<std::vector<cv::Point3f>> object(views.size());
  std::vector<std::vector<cv::Point2f>> image(views.size());
  for (std::size_t v = 0; v < views.size(); ++v) {
    const CalibrationView& view = views[v];
    const std::string name = view.name.empty() ? fmt::format("view {}", v) : view.name;
    if (view.p_board_mm.size() != view.pixels.size()) {
      return fail(Errc::invalid_argument, fmt::format("{}: {} board points but {} image points", name, view.p_board_mm.size(),
                                                      view.pixels.size()));
    }
    if (view.pixels.size() < options.min_points_per_view) {
      return fail(Errc::invalid_argument, fmt::format("{}: {} points, at least {} are needed", name, view.pixels.size(),
                                                      options.min_points_per_view));
    }
    for (std::size_t i = 0; i < view.pixels.size(); ++i) {
      if (!view.p_board_mm[i].allFinite() || !view.pixels[i].allFinite()) {
        return fail(Errc::invalid_argument, fmt::format("{}: point {} is NaN or Inf", name, i));
      }
      if (std::abs(view.p_board_mm[i].z()) > 1e-9) {
        return fail(Errc::invalid_argument, fmt::format("{}: board point {} has z = {} mm; a calibration board is planar (z = 0)",
                                                        name, i, view.p_board_mm[i].z()));
      }
      object[v].emplace_back(static_cast<float>(view.p_board_mm[i].x()), static_cast<float>(view.p_board_mm[i].y()), 0.0f);
      image[v].emplace_back(static_cast<float>(view.pixels[i].x()), static_cast<float>(view.pixels[i].y()));
    }
  }
  int flags = 0;
  if (options.distortion_terms == 4) flags |= cv::CALIB_FIX_K3;
  if (options.distortion_terms == 8) flags |= cv::CALIB_RATIONAL_MODEL;
  if (options.zero_tangential) flags |= cv::CALIB_ZERO_TANGENT_DIST;
  if (options.fix_aspect_ratio) flags |= cv::CALIB_FIX_ASPECT_RATIO;
  cv::Mat K, D, std_intrinsics, std_extrinsics, per_view;
  std::vector<cv::Mat> rvecs, tvecs;
  double rms = 0;
  try {
    rms = cv::calibrateCamera(object, image, cv::Size(image_width, image_height), K, D, rvecs, tvecs, std_intrinsics,
                              std_extrinsics, per_view, flags,
                              cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 30, DBL_EPSILON));
  } catch (const cv::Exception& e) {
    return fail(Errc::ill_conditioned, fmt::format("the views cannot determine a camera: {}", e.err));
  }
  if (!std::isfinite(rms) || !cv::checkRange(K) || !cv::checkRange(D) || K.at<double>(0, 0) <= 0 || K.at<double>(1, 1) <= 0) {
    return fail(Errc::ill_conditioned, "the calibration did not converge to a finite camera; vary the board's pose between views");
  }
  CameraCalibration out;
  out.image_width = image_width;
  out.image_height = image_height;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) out.K(r, c) = K.at<double>(r, c);
  }
  const int terms = options.distortion_terms;
  for (int i = 0; i < terms; ++i) out.distortion.push_back(D.at<double>(0, i));
  out.rms_px = rms;
  for (std::size_t v = 0; v < views.size(); ++v) {
    out.view_rms_px.push_back(per_view.at<double>(static_cast<int>(v)));
    Rigid3 T = Rigid3::Identity();
    T.linear() = so3_exp(Eigen::Vector3d(rvecs[v].at<double>(0), rvecs[v].at<double>(1), rvecs[v].at<double>(2)));
    T.translation() = Eigen::Vector3d(tvecs[v].at<double>(0), tvecs[v].at<double>(1), tvecs[v].at<double>(2));
    out.T_camera_board.push_back(T);
  }
  for (int i = 0; i < 4; ++i) out.sigma_fx_fy_cx_cy_px(i) = std_intrinsics.at<double>(i);
  return out;
}

}  // namespace ignav::calibration
