// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/sim/accuracy_experiment.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>

#include <fmt/format.h>
#include <opencv2/aruco.hpp>

#include "ignav/core/rigid.hpp"
#include "ignav/tracking/aruco_dictionary.hpp"
#include "ignav/tracking/marker_tracker.hpp"

namespace ignav::sim {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

Rigid3 translation(double x, double y, double z) {
  Rigid3 T = Rigid3::Identity();
  T.translation() = Eigen::Vector3d(x, y, z);
  return T;
}

/// Mean of ||T_known p - T_est p|| over the targets.
double tre_mm(const Rigid3& T_known, const Rigid3& T_est, const std::vector<Eigen::Vector3d>& targets) {
  double sum = 0;
  for (const auto& p : targets) sum += (T_known * p - T_est * p).norm();
  return sum / static_cast<double>(targets.size());
}

AccuracySummary summarize(const std::vector<double>& values) {
  std::vector<double> v;
  for (double x : values) {
    if (std::isfinite(x)) v.push_back(x);
  }
  AccuracySummary s;
  s.measured = static_cast<int>(v.size());
  if (v.empty()) {
    s.median_mm = s.p95_mm = s.max_mm = kNaN;
    return s;
  }
  std::sort(v.begin(), v.end());
  const auto at = [&](double q) {  // linear interpolation between order statistics
    const double i = q * static_cast<double>(v.size() - 1);
    const auto lo = static_cast<std::size_t>(std::floor(i));
    const auto hi = std::min(lo + 1, v.size() - 1);
    return v[lo] + (i - static_cast<double>(lo)) * (v[hi] - v[lo]);
  };
  s.median_mm = at(0.5);
  s.p95_mm = at(0.95);
  s.max_mm = v.back();
  return s;
}

/// The paper's method on one frame: default detection (no corner refinement), each marker posed
/// alone, the object's pose taken from its marker.
Result<Rigid3> paper_relative(const cv::Mat& image, const io::CameraIntrinsics& camera,
                              const std::vector<io::ToolDefinition>& plates, const AccuracyExperimentOptions& options) {
  const auto dictionary = cv::aruco::getPredefinedDictionary(*tracking::opencv_dictionary(options.dictionary));
  std::vector<std::vector<cv::Point2f>> corners;
  std::vector<int> ids;
  cv::aruco::detectMarkers(image, dictionary, corners, ids);
  cv::Mat K, D = cv::Mat(camera.distortion, true).reshape(1, 1);
  K = (cv::Mat_<double>(3, 3) << camera.K(0, 0), camera.K(0, 1), camera.K(0, 2), camera.K(1, 0), camera.K(1, 1),
       camera.K(1, 2), camera.K(2, 0), camera.K(2, 1), camera.K(2, 2));
  std::array<std::optional<Rigid3>, 2> T_camera_plate;
  for (std::size_t p = 0; p < 2; ++p) {
    const io::MarkerDefinition& marker = plates[p].markers[0];
    const auto it = std::find(ids.begin(), ids.end(), marker.id);
    if (it == ids.end()) continue;
    std::vector<cv::Vec3d> rvecs, tvecs;
    cv::aruco::estimatePoseSingleMarkers(std::vector<std::vector<cv::Point2f>>{corners[static_cast<std::size_t>(it - ids.begin())]},
                                         static_cast<float>(options.marker_mm), K, D, rvecs, tvecs);
    Rigid3 T_camera_marker = Rigid3::Identity();
    T_camera_marker.linear() = so3_exp(Eigen::Vector3d(rvecs[0][0], rvecs[0][1], rvecs[0][2]));
    T_camera_marker.translation() = Eigen::Vector3d(tvecs[0][0], tvecs[0][1], tvecs[0][2]);
    T_camera_plate[p] = T_camera_marker * marker.T_tool_marker.inverse();
  }
  if (!T_camera_plate[0] || !T_camera_plate[1]) {
    return fail(Errc::not_found, fmt::format("marker {} not detected", !T_camera_plate[0] ? plates[0].markers[0].id
                                                                                           : plates[1].markers[0].id));
  }
  return Rigid3(T_camera_plate[0]->inverse() * *T_camera_plate[1]);
}

}  // namespace

std::string AccuracyLocation::name() const {
  return fmt::format("r{}{}@{:g}", row + 1, static_cast<char>('a' + column), height_mm);
}

std::vector<io::ToolDefinition> accuracy_plates(const AccuracyExperimentOptions& options) {
  const double half = options.plate_pitch_mm / 2;
  std::vector<io::ToolDefinition> plates;
  for (int p = 0; p < 2; ++p) {
    io::ToolDefinition plate{p == 0 ? "PlateA" : "PlateB", options.dictionary, {}, std::nullopt};
    plate.markers.push_back(io::MarkerDefinition{2 * p, options.marker_mm, translation(0, half, 0)});
    plate.markers.push_back(io::MarkerDefinition{2 * p + 1, options.marker_mm, translation(0, -half, 0)});
    plates.push_back(std::move(plate));
  }
  return plates;
}

Result<AccuracyResult> run_accuracy_experiment(const io::CameraIntrinsics& camera, const AccuracyExperimentOptions& options,
                                               const AccuracyFrames& frames, const std::function<void(double)>& progress) {
  if (options.frames < 1 || options.targets < 1) {
    return fail(Errc::invalid_argument, fmt::format("frames {} and targets {} must be at least 1", options.frames, options.targets));
  }
  if (!(options.marker_mm > 0) || !(options.separation_mm > 0) || !(options.plate_pitch_mm > options.marker_mm)) {
    return fail(Errc::invalid_argument, fmt::format("marker {} mm, separation {} mm and plate pitch {} mm (more than the marker) "
                                                    "must be positive",
                                                    options.marker_mm, options.separation_mm, options.plate_pitch_mm));
  }
  if (!tracking::opencv_dictionary(options.dictionary)) {
    return fail(Errc::invalid_argument, fmt::format("unknown dictionary '{}'", options.dictionary));
  }
  const std::vector<io::ToolDefinition> plates = accuracy_plates(options);
  const Rigid3 T_known = translation(options.separation_mm, 0, 0);  // T_plateA_plateB
  AccuracyResult result;
  std::mt19937 rng(options.seed);
  std::uniform_real_distribution<double> u(0.0, 100.0);
  for (int i = 0; i < options.targets; ++i) result.targets_mm.emplace_back(u(rng), u(rng), u(rng));

  std::vector<double> paper, ours;
  const int total = 27;
  int done = 0;
  for (int row = 0; row < 3; ++row) {
    for (int column = 0; column < 3; ++column) {
      for (int h = 0; h < 3; ++h) {
        AccuracyRow r;
        r.location = AccuracyLocation{row, column, h, options.heights_mm[static_cast<std::size_t>(h)]};
        auto images = frames(r.location);
        if (!images) return std::unexpected(images.error());
        if (images->empty()) return fail(Errc::invalid_argument, fmt::format("{}: no images", r.location.name()));
        auto p = paper_relative(images->front(), camera, plates, options);
        r.tre_paper_mm = p ? tre_mm(T_known, *p, result.targets_mm) : kNaN;
        if (!p) r.note = "paper: " + p.error().message;

        // ignav: a fresh tracker per location (the objects were moved), every frame tracked in turn.
        tracking::MarkerTrackerOptions tracker_options;
        tracker_options.reference = "PlateA";
        auto tracker = tracking::MarkerTracker::create(plates, camera, tracker_options);
        if (!tracker) return std::unexpected(tracker.error());
        std::vector<Eigen::Matrix3d> rotations;
        Eigen::Vector3d t_sum = Eigen::Vector3d::Zero();
        for (const cv::Mat& image : *images) {
          auto frame = tracker->track(image, Clock::time_point{});
          if (!frame) return std::unexpected(frame.error());
          const ToolPose& pose = frame->tracking.tools.front();  // PlateB relative to PlateA
          if (pose.status != ToolStatus::ok) continue;
          rotations.push_back(pose.T_tracker_tool.linear());
          t_sum += pose.T_tracker_tool.translation();
        }
        r.ignav_frames = static_cast<int>(rotations.size());
        r.tre_ignav_mm = kNaN;
        if (!rotations.empty()) {
          auto mean = mean_rotation(rotations);
          if (mean) {
            Rigid3 T = Rigid3::Identity();
            T.linear() = mean->R;
            T.translation() = t_sum / static_cast<double>(rotations.size());
            r.tre_ignav_mm = tre_mm(T_known, T, result.targets_mm);
          }
        } else {
          r.note += std::string(r.note.empty() ? "" : "; ") + "ignav: both plates never tracked together";
        }
        paper.push_back(r.tre_paper_mm);
        ours.push_back(r.tre_ignav_mm);
        result.rows.push_back(std::move(r));
        if (progress) progress(static_cast<double>(++done) / total);
      }
    }
  }
  result.paper = summarize(paper);
  result.ignav = summarize(ours);
  return result;
}

Result<AccuracyFrames> simulated_accuracy_frames(const PinholeCamera& camera, const AccuracyExperimentOptions& options,
                                                 const SimulatedAccuracySetup& setup) {
  auto renderer = CameraRenderer::create(camera, setup.render);
  if (!renderer) return std::unexpected(renderer.error());
  if (!(setup.camera_height_mm > options.heights_mm.back() + 100)) {
    return fail(Errc::invalid_argument, fmt::format("the camera ({} mm) must be at least 100 mm above the highest location ({} mm)",
                                                    setup.camera_height_mm, options.heights_mm.back()));
  }
  // World: the table, z up. The camera looks down at the origin, tilted about its x axis.
  const double tilt = setup.camera_tilt_deg * std::numbers::pi / 180;
  Rigid3 T_world_camera = Rigid3::Identity();
  T_world_camera.linear() = so3_exp(Eigen::Vector3d(std::numbers::pi + tilt, 0, 0));
  T_world_camera.translation() = Eigen::Vector3d(0, -setup.camera_height_mm * std::tan(tilt), setup.camera_height_mm);
  const Rigid3 T_camera_world = T_world_camera.inverse();
  const std::vector<io::ToolDefinition> plates = accuracy_plates(options);
  auto shared = std::make_shared<CameraRenderer>(std::move(*renderer));

  // Sheets of both plates with the pair centred at c (world, mm); plate frames parallel to the world.
  const auto sheets_at = [plates, options](const Eigen::Vector3d& c) -> Result<std::vector<PrintedSheet>> {
    std::vector<PrintedSheet> sheets;
    for (std::size_t p = 0; p < 2; ++p) {
      const Rigid3 T_world_plate = translation(c.x() + (p == 0 ? -0.5 : 0.5) * options.separation_mm, c.y(), c.z());
      for (const auto& m : plates[p].markers) {
        auto sheet = aruco_marker_sheet(options.dictionary, m.id, m.size_mm, T_world_plate * m.T_tool_marker);
        if (!sheet) return std::unexpected(sheet.error());
        sheets.push_back(std::move(*sheet));
      }
    }
    return sheets;
  };
  const auto fits = [camera, T_camera_world](const std::vector<PrintedSheet>& sheets) {
    for (const auto& sheet : sheets) {
      for (double sx : {-0.5, 0.5}) {
        for (double sy : {-0.5, 0.5}) {
          const Eigen::Vector3d p = T_camera_world * sheet.T_world_sheet * Eigen::Vector3d(sx * sheet.width_mm, sy * sheet.height_mm, 0);
          if (p.z() <= 0) return false;
          const Eigen::Vector2d px = camera.project(p);
          if (px.x() < 4 || px.y() < 4 || px.x() > camera.width - 5 || px.y() > camera.height - 5) return false;
        }
      }
    }
    return true;
  };
  return AccuracyFrames([=](const AccuracyLocation& where) -> Result<std::vector<cv::Mat>> {
    // The grid point of the view, back-projected onto the plane of this height; pulled towards the
    // image centre until the whole pair is in view.
    const std::array<double, 3> fraction{0.2, 0.5, 0.8};
    std::vector<PrintedSheet> sheets;
    for (double pull = 1.0; pull > 0.05; pull *= 0.92) {
      const double u = 0.5 * camera.width + pull * (fraction[static_cast<std::size_t>(where.column)] - 0.5) * camera.width;
      const double v = 0.5 * camera.height + pull * (fraction[static_cast<std::size_t>(where.row)] - 0.5) * camera.height;
      const Eigen::Vector3d ray_world = T_world_camera.linear() * Eigen::Vector3d((u - camera.cx) / camera.fx, (v - camera.cy) / camera.fy, 1);
      const Eigen::Vector3d origin = T_world_camera.translation();
      const double s = (where.height_mm - origin.z()) / ray_world.z();
      auto candidate = sheets_at(origin + s * ray_world);
      if (!candidate) return std::unexpected(candidate.error());
      if (fits(*candidate)) {
        sheets = std::move(*candidate);
        break;
      }
    }
    if (sheets.empty()) return fail(Errc::invalid_argument, fmt::format("{}: the pair does not fit in the view", where.name()));
    std::mt19937 rng(options.seed * 7919u + static_cast<std::uint32_t>(where.row * 9 + where.column * 3 + where.height));
    const double gain = std::uniform_real_distribution<double>(0.85, 1.15)(rng);
    std::vector<cv::Mat> images;
    for (int f = 0; f < options.frames; ++f) {
      cv::Mat image = shared->render(sheets, T_camera_world).image;
      image.convertTo(image, CV_8U, gain);
      images.push_back(image);
    }
    return images;
  });
}

}  // namespace ignav::sim
