// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/tracking/calibration_check.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>

#include <fmt/format.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

#include "ignav/core/rigid.hpp"
#include "ignav/tracking/detection.hpp"

namespace ignav::tracking {

Rigid3 CheckPattern::T_a_b() const {
  Rigid3 T = Rigid3::Identity();
  T.linear() = so3_exp(Eigen::Vector3d(0, 0, std::numbers::pi / 2));
  T.translation() = Eigen::Vector3d(distance_mm, 0, 0);
  return T;
}

namespace {

constexpr double kDeg = 180.0 / std::numbers::pi;

struct Candidate {
  Rigid3 T;
  double rms = 0.0;
};

std::vector<Candidate> marker_poses(const MarkerObservation& m, double size_mm, const cv::Mat& K, const cv::Mat& D) {
  const double h = size_mm / 2;
  const std::vector<cv::Point3d> object{{-h, h, 0}, {h, h, 0}, {h, -h, 0}, {-h, -h, 0}};
  std::vector<cv::Point2d> image;
  for (const auto& c : m.corners_px) image.emplace_back(c.x(), c.y());
  std::vector<cv::Mat> rvecs, tvecs;
  std::vector<double> errors;
  cv::solvePnPGeneric(object, image, K, D, rvecs, tvecs, false, cv::SOLVEPNP_IPPE_SQUARE, cv::noArray(), cv::noArray(), errors);
  std::vector<Candidate> out;
  for (std::size_t i = 0; i < rvecs.size(); ++i) {
    Rigid3 T = Rigid3::Identity();
    T.linear() = so3_exp(Eigen::Vector3d(rvecs[i].at<double>(0), rvecs[i].at<double>(1), rvecs[i].at<double>(2)));
    T.translation() = Eigen::Vector3d(tvecs[i].at<double>(0), tvecs[i].at<double>(1), tvecs[i].at<double>(2));
    out.push_back({T, i < errors.size() ? errors[i] : 0.0});
  }
  return out;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

}  // namespace

Result<CheckView> check_view(const cv::Mat& image, const io::CameraIntrinsics& camera, const CheckPattern& pattern) {
  if (camera.image_width <= 0 || !(camera.K(0, 0) > 0)) return fail(Errc::invalid_argument, "the intrinsics are not a camera");
  if (image.cols != camera.image_width || image.rows != camera.image_height) {
    return fail(Errc::invalid_argument, fmt::format("image is {}x{} px but the camera was calibrated at {}x{}", image.cols, image.rows,
                                                    camera.image_width, camera.image_height));
  }
  cv::Mat K, D = cv::Mat(camera.distortion, true).reshape(1, 1);
  cv::eigen2cv(camera.K, K);
  auto detector = MarkerDetector::create(pattern.dictionary, {}, K, D);
  if (!detector) return std::unexpected(detector.error());
  auto grey = to_grey(image);
  if (!grey) return std::unexpected(grey.error());
  auto markers = detector->detect(*grey);
  if (!markers) return std::unexpected(markers.error());
  const auto find = [&](int id) -> const MarkerObservation* {
    for (const auto& m : *markers) {
      if (m.id == id) return &m;
    }
    return nullptr;
  };
  const MarkerObservation* a = find(pattern.id_a);
  const MarkerObservation* b = find(pattern.id_b);
  if (a == nullptr || b == nullptr) {
    return fail(Errc::not_found, fmt::format("marker {} of the check pattern not seen", a == nullptr ? pattern.id_a : pattern.id_b));
  }
  const auto pa = marker_poses(*a, pattern.marker_mm, K, D);
  const auto pb = marker_poses(*b, pattern.marker_mm, K, D);
  if (pa.empty() || pb.empty()) return fail(Errc::ill_conditioned, "no pose for a marker of the check pattern");
  // The markers lie on one flat sheet: keep the pair of planar solutions whose normals agree.
  double best = 1e9;
  CheckView view;
  for (const auto& ca : pa) {
    for (const auto& cb : pb) {
      const double normals = std::acos(std::clamp(ca.T.linear().col(2).dot(cb.T.linear().col(2)), -1.0, 1.0));
      if (normals >= best) continue;
      best = normals;
      const Rigid3 T_a_b = ca.T.inverse() * cb.T;
      view.distance_mm = (cb.T.translation() - ca.T.translation()).norm();
      view.distance_error_mm = view.distance_mm - pattern.distance_mm;
      view.angle_error_deg = rotation_angle_rad(pattern.T_a_b(), T_a_b) * kDeg;
      view.rms_px = std::sqrt(0.5 * (ca.rms * ca.rms + cb.rms * cb.rms));
    }
  }
  return view;
}

Result<CheckSummary> summarize_check(const std::vector<CheckView>& views, const CheckThresholds& t) {
  if (views.empty()) return fail(Errc::invalid_argument, "no view of the check pattern to judge the calibration by");
  std::vector<double> d, a;
  for (const auto& v : views) {
    d.push_back(std::abs(v.distance_error_mm));
    a.push_back(std::abs(v.angle_error_deg));
  }
  CheckSummary s;
  s.median_distance_error_mm = median(d);
  s.max_distance_error_mm = *std::max_element(d.begin(), d.end());
  s.median_angle_error_deg = median(a);
  s.max_angle_error_deg = *std::max_element(a.begin(), a.end());
  s.pass = s.median_distance_error_mm <= t.max_distance_error_mm && s.median_angle_error_deg <= t.max_angle_error_deg;
  if (!s.pass) {
    s.advice = fmt::format(
        "recalibrate: the pattern measures {:.2f} mm / {:.2f} deg off (limits {:.2f} mm / {:.2f} deg). Take 15-25 views of the "
        "board filling the image, tilted up to 45 degrees and reaching its corners, with the board flat and its square size "
        "measured on the print; keep focus and resolution as they will be used",
        s.median_distance_error_mm, s.median_angle_error_deg, t.max_distance_error_mm, t.max_angle_error_deg);
  }
  return s;
}

}  // namespace ignav::tracking
