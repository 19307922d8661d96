// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/tracking/marker_tracker.hpp"

#include <algorithm>
#include <limits>
#include <cmath>
#include <set>

#include <fmt/format.h>
#include <opencv2/aruco.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>
#include <opencv2/imgproc.hpp>

#include "ignav/core/rigid.hpp"
#include "ignav/tracking/aruco_dictionary.hpp"
#include "ignav/tracking/detection.hpp"
#include "normalized_pnp.hpp"

namespace ignav::tracking {
namespace {

Rigid3 to_rigid3(const cv::Vec3d& rvec, const cv::Vec3d& tvec) {
  Rigid3 T = Rigid3::Identity();
  T.linear() = so3_exp(Eigen::Vector3d(rvec[0], rvec[1], rvec[2]));
  T.translation() = Eigen::Vector3d(tvec[0], tvec[1], tvec[2]);
  return T;
}

void to_cv(const Rigid3& T, cv::Vec3d& rvec, cv::Vec3d& tvec) {
  const Eigen::Vector3d w = so3_log(T.linear());
  rvec = cv::Vec3d(w.x(), w.y(), w.z());
  tvec = cv::Vec3d(T.translation().x(), T.translation().y(), T.translation().z());
}

/// A marker's corners in its own frame, in OpenCV's (and IPPE_SQUARE's) order.
std::array<Eigen::Vector3d, 4> marker_corners(double size_mm) {
  const double h = size_mm / 2;
  return {Eigen::Vector3d(-h, h, 0), Eigen::Vector3d(h, h, 0), Eigen::Vector3d(h, -h, 0), Eigen::Vector3d(-h, -h, 0)};
}

}  // namespace

Result<MarkerTracker> MarkerTracker::create(std::vector<io::ToolDefinition> tools, const io::CameraIntrinsics& camera,
                                            const MarkerTrackerOptions& options) {
  if (tools.empty()) return fail(Errc::invalid_argument, "no tools to track");
  if (camera.image_width <= 0 || !(camera.K(0, 0) > 0) || !(camera.K(1, 1) > 0)) {
    return fail(Errc::invalid_argument, "the camera intrinsics are not a camera (image size or focal length)");
  }
  const std::string& dictionary = tools.front().dictionary;
  std::set<int> ids;
  for (const auto& tool : tools) {
    if (tool.dictionary != dictionary) {
      return fail(Errc::invalid_argument, fmt::format("tools '{}' ({}) and '{}' ({}) use different dictionaries; one image "
                                                      "is searched for one dictionary",
                                                      tools.front().name, dictionary, tool.name, tool.dictionary));
    }
    for (const auto& m : tool.markers) {
      if (!ids.insert(m.id).second) {
        return fail(Errc::invalid_argument, fmt::format("marker id {} is used by two tools (again in '{}')", m.id, tool.name));
      }
    }
  }
  if (!opencv_dictionary(dictionary)) return fail(Errc::invalid_argument, fmt::format("unknown dictionary '{}'", dictionary));
  if (!(options.search_margin >= 0) || options.full_search_every < 1) {
    return fail(Errc::invalid_argument, fmt::format("search_margin {} must be >= 0 and full_search_every {} >= 1",
                                                    options.search_margin, options.full_search_every));
  }
  if (options.filter) {
    if (auto ok = validate(*options.filter); !ok) return std::unexpected(ok.error());
  }
  cv::Mat K, D;
  cv::eigen2cv(camera.K, K);
  D = cv::Mat(camera.distortion, true).reshape(1, 1);
  auto detector = MarkerDetector::create(
      dictionary, MarkerDetectionOptions{options.refine_corners, options.aruco3, options.aruco3_min_marker_fraction}, K, D);
  if (!detector) return std::unexpected(detector.error());
  if (options.reference &&
      std::none_of(tools.begin(), tools.end(), [&](const io::ToolDefinition& t) { return t.name == *options.reference; })) {
    return fail(Errc::invalid_argument, fmt::format("the reference '{}' is not one of the tools", *options.reference));
  }
  return MarkerTracker(std::move(tools), camera, options, std::move(*detector));
}

MarkerTracker::MarkerTracker(std::vector<io::ToolDefinition> tools, const io::CameraIntrinsics& camera,
                             const MarkerTrackerOptions& options, MarkerDetector detector)
    : tools_(std::move(tools)),
      camera_(camera),
      options_(options),
      previous_(tools_.size()),
      filters_(tools_.size(), PoseFilter(options.filter.value_or(OneEuroOptions{}))),
      detector_(std::move(detector)),
      seen_(tools_.size()) {
  cv::eigen2cv(camera.K, K_);
  D_ = cv::Mat(camera.distortion, true).reshape(1, 1);
  for (std::size_t t = 0; t < tools_.size(); ++t) {
    for (std::size_t m = 0; m < tools_[t].markers.size(); ++m) marker_index_[tools_[t].markers[m].id] = {t, m};
  }
}

Result<MarkerFrame> MarkerTracker::track(const cv::Mat& image, Clock::time_point stamp) {
  if (image.empty() || image.depth() != CV_8U || (image.channels() != 1 && image.channels() != 3)) {
    return fail(Errc::invalid_argument, "expected an 8-bit grey or colour image");
  }
  if (image.cols != camera_.image_width || image.rows != camera_.image_height) {
    return fail(Errc::invalid_argument, fmt::format("image is {}x{} px but the camera was calibrated at {}x{}", image.cols,
                                                    image.rows, camera_.image_width, camera_.image_height));
  }
  auto grey = to_grey(image);
  if (!grey) return std::unexpected(grey.error());
  std::vector<MarkerObservation> markers;
  bool full = true;
  std::vector<cv::Rect> windows;
  // The periodic full search looks for what the windows cannot hold: a tool not in view, or a
  // marker of a tool that was not found last time. With every marker of every tool in view there
  // is nothing left to find, and the windows alone are searched until something goes missing.
  bool everything_seen = true;
  for (std::size_t t = 0; t < tools_.size(); ++t) {
    everything_seen = everything_seen && seen_[t] && seen_[t]->markers >= static_cast<int>(tools_[t].markers.size());
  }
  if (options_.search_near_last && (everything_seen || frames_since_full_ + 1 < options_.full_search_every)) {
    windows = search_windows(grey->size());
    // The threshold scales that can matter for markers of the size seen last time: up to the first
    // of OpenCV's windows (3, 13, 23 px) that spans two cells of the smallest marker side. A
    // window far wider than a cell only averages the pattern; a marker the narrower scales miss
    // brings the full search below. Measured on the busy benchmark (cells of 4 to 9 px): scales
    // 3 and 13 find the markers and corners that all three find, in 0.8 of the time.
    double side_px = std::numeric_limits<double>::infinity();
    for (const auto& seen : seen_) {
      if (seen) side_px = std::min(side_px, seen->min_side_px);
    }
    int threshold_window = 0;
    if (std::isfinite(side_px)) {
      const double cell_px = side_px / static_cast<double>(detector_.cells_per_side());
      threshold_window = 3;
      while (threshold_window < 2 * cell_px && threshold_window < 23) threshold_window += 10;
    }
    for (const cv::Rect& w : windows) {
      auto found = detector_.detect(*grey, w, threshold_window);
      if (!found) return std::unexpected(found.error());
      for (const MarkerObservation& m : *found) {
        if (std::none_of(markers.begin(), markers.end(), [&](const MarkerObservation& o) { return o.id == m.id; })) {
          markers.push_back(m);
        }
      }
    }
    // Enough only if every tool searched for shows at least as many markers as last time.
    full = windows.empty();
    for (std::size_t t = 0; t < tools_.size() && !full; ++t) {
      if (!seen_[t]) continue;
      const int count = static_cast<int>(std::count_if(markers.begin(), markers.end(), [&](const MarkerObservation& m) {
        const auto it = marker_index_.find(m.id);
        return it != marker_index_.end() && it->second.first == t;
      }));
      full = count < seen_[t]->markers;
    }
  }
  if (full) {
    auto found = detector_.detect(*grey);
    if (!found) return std::unexpected(found.error());
    markers = std::move(*found);
    frames_since_full_ = 0;
  } else {
    ++frames_since_full_;
  }
  remember_where(markers);
  MarkerFrame out = solve(std::move(markers), stamp);
  out.full_search = full;
  out.search_windows = full ? 0 : static_cast<int>(windows.size());
  return out;
}

std::vector<cv::Rect> MarkerTracker::search_windows(const cv::Size& image) const {
  const cv::Rect full(0, 0, image.width, image.height);
  std::vector<cv::Rect> windows;
  for (const auto& seen : seen_) {
    if (!seen) continue;
    const double grow = options_.search_margin * std::max(seen->box.width, seen->box.height) + 8.0;
    const cv::Rect2d grown(seen->box.x - grow, seen->box.y - grow, seen->box.width + 2 * grow, seen->box.height + 2 * grow);
    const cv::Rect w = cv::Rect(cv::Point(static_cast<int>(std::floor(grown.x)), static_cast<int>(std::floor(grown.y))),
                                cv::Point(static_cast<int>(std::ceil(grown.br().x)), static_cast<int>(std::ceil(grown.br().y)))) &
                       full;
    if (w.width > 0 && w.height > 0) windows.push_back(w);
  }
  // Overlapping windows become one, so that no marker is cut in two or found twice.
  for (bool merged = true; merged;) {
    merged = false;
    for (std::size_t i = 0; i < windows.size() && !merged; ++i) {
      for (std::size_t j = i + 1; j < windows.size() && !merged; ++j) {
        if ((windows[i] & windows[j]).area() > 0) {
          windows[i] |= windows[j];
          windows.erase(windows.begin() + static_cast<std::ptrdiff_t>(j));
          merged = true;
        }
      }
    }
  }
  return windows;
}

void MarkerTracker::remember_where(const std::vector<MarkerObservation>& markers) {
  std::vector<std::optional<Seen>> seen(tools_.size());
  for (const MarkerObservation& m : markers) {
    const auto it = marker_index_.find(m.id);
    if (it == marker_index_.end()) continue;
    double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
    for (const auto& c : m.corners_px) {
      x0 = std::min(x0, c.x());
      y0 = std::min(y0, c.y());
      x1 = std::max(x1, c.x());
      y1 = std::max(y1, c.y());
    }
    auto& s = seen[it->second.first];
    const cv::Rect2d box(x0, y0, x1 - x0, y1 - y0);
    double side = std::numeric_limits<double>::infinity();
    for (std::size_t k = 0; k < 4; ++k) side = std::min(side, (m.corners_px[k] - m.corners_px[(k + 1) % 4]).norm());
    if (!s) {
      s = Seen{box, 1, side};
    } else {
      s->box |= box;
      ++s->markers;
      s->min_side_px = std::min(s->min_side_px, side);
    }
  }
  seen_ = std::move(seen);
}

MarkerFrame MarkerTracker::solve(std::vector<MarkerObservation> markers, Clock::time_point stamp) {
  MarkerFrame out;
  out.stamp = stamp;
  out.markers = std::move(markers);
  // Every corner undistorted once, onto the normalised plane: candidates are scored and refined
  // there with a pinhole model; only the poses reported are re-projected through the distortion.
  std::vector<cv::Point2d> pixels, undistorted;
  pixels.reserve(4 * out.markers.size());
  for (const MarkerObservation& obs : out.markers) {
    for (const auto& c : obs.corners_px) pixels.emplace_back(c.x(), c.y());
  }
  if (!pixels.empty()) cv::undistortPoints(pixels, undistorted, K_, D_);
  const double focal_px = 0.5 * (camera_.K(0, 0) + camera_.K(1, 1));
  const cv::Matx33d identity = cv::Matx33d::eye();
  for (std::size_t t = 0; t < tools_.size(); ++t) {
    const io::ToolDefinition& tool = tools_[t];
    ToolEstimate estimate;
    estimate.tool = FrameId{tool.name};
    std::vector<Eigen::Vector3d> object;  // tool frame
    std::vector<Eigen::Vector2d> normalized;
    std::vector<cv::Point3d> object_cv;   // the same points, and their pixels, for the exact RMS
    std::vector<cv::Point2d> pixels_cv;
    std::vector<Rigid3> candidates;
    for (std::size_t o = 0; o < out.markers.size(); ++o) {
      const MarkerObservation& obs = out.markers[o];
      const auto it = marker_index_.find(obs.id);
      if (it == marker_index_.end() || it->second.first != t) continue;
      const io::MarkerDefinition& def = tool.markers[it->second.second];
      std::array<cv::Point3d, 4> marker_object;
      std::array<cv::Point2d, 4> marker_image;
      const auto corners = marker_corners(def.size_mm);
      for (std::size_t k = 0; k < 4; ++k) {
        marker_object[k] = cv::Point3d(corners[k].x(), corners[k].y(), 0.0);
        marker_image[k] = undistorted[4 * o + k];
        object.push_back(def.T_tool_marker * corners[k]);
        normalized.emplace_back(marker_image[k].x, marker_image[k].y);
        object_cv.emplace_back(object.back().x(), object.back().y(), object.back().z());
        pixels_cv.push_back(pixels[4 * o + k]);
      }
      // IPPE gives both planar solutions of the lone marker; each is a candidate for the whole tool.
      std::vector<cv::Vec3d> rvecs, tvecs;
      cv::solvePnPGeneric(marker_object, marker_image, identity, cv::noArray(), rvecs, tvecs, false, cv::SOLVEPNP_IPPE_SQUARE);
      for (std::size_t s = 0; s < rvecs.size(); ++s) candidates.push_back(to_rigid3(rvecs[s], tvecs[s]) * def.T_tool_marker.inverse());
      ++estimate.markers;
    }
    if (estimate.markers == 0 || candidates.empty()) {
      estimate.status = ToolStatus::missing;
      previous_[t].reset();  // a pose from before the tool vanished must not decide a later ambiguity
      filters_[t].reset();
      out.tools.push_back(estimate);
      continue;
    }
    const auto rms_px_of = [&](const Rigid3& T) {
      cv::Vec3d rvec, tvec;
      to_cv(T, rvec, tvec);
      std::vector<cv::Point2d> projected;
      cv::projectPoints(object_cv, rvec, tvec, K_, D_, projected);
      double sum = 0;
      for (std::size_t i = 0; i < projected.size(); ++i) {
        const cv::Point2d d = projected[i] - pixels_cv[i];
        sum += d.dot(d);
      }
      return std::sqrt(sum / static_cast<double>(projected.size()));
    };
    // Refine candidates on all corners of the tool, then rank them. Candidates are taken in the
    // order of how well they already fit all corners, and one that lies within a few degrees and
    // millimetres of a candidate already refined is not refined again (it reaches the same
    // minimum): the several markers of a tool give nearly the same right pose.
    struct Solution {
      Rigid3 T;
      double rms;  ///< px: the normalised-plane RMS times the focal length while ranking, then exact
    };
    std::vector<std::pair<double, std::size_t>> order;
    order.reserve(candidates.size());
    for (std::size_t c = 0; c < candidates.size(); ++c) order.emplace_back(detail::normalized_rms(candidates[c], object, normalized), c);
    std::sort(order.begin(), order.end());
    std::vector<Solution> solutions;
    std::vector<Rigid3> refined_from;
    for (const auto& [unrefined_rms, c] : order) {
      if (!std::isfinite(unrefined_rms)) break;  // the rest put corners behind the camera
      const Rigid3& start = candidates[c];
      const bool covered = std::any_of(refined_from.begin(), refined_from.end(), [&](const Rigid3& r) {
        return rotation_angle_rad(r, start) < 0.05 && translation_distance_mm(r, start) < 5.0;
      });
      if (covered) continue;
      refined_from.push_back(start);
      const detail::NormalizedPose refined = detail::refine_normalized(start, object, normalized);
      if (!std::isfinite(refined.rms)) continue;  // behind the camera
      const bool duplicate = std::any_of(solutions.begin(), solutions.end(), [&](const Solution& s) {
        return rotation_angle_rad(s.T, refined.T_camera_object) < 0.02 && translation_distance_mm(s.T, refined.T_camera_object) < 1.0;
      });
      if (!duplicate) solutions.push_back({refined.T_camera_object, refined.rms * focal_px});
    }
    if (solutions.empty()) {
      estimate.status = ToolStatus::missing;
      filters_[t].reset();
      out.tools.push_back(estimate);
      continue;
    }
    std::sort(solutions.begin(), solutions.end(), [](const Solution& a, const Solution& b) { return a.rms < b.rms; });
    const Solution* best = &solutions.front();
    const Solution* rival = nullptr;
    for (const Solution& s : solutions) {
      if (rotation_angle_rad(s.T, best->T) > 0.17) {  // a genuinely different pose (> 10 degrees)
        rival = &s;
        break;
      }
    }
    // The two that are reported and compared, in pixels through the distortion model.
    solutions.front().rms = rms_px_of(solutions.front().T);
    if (rival != nullptr) solutions[static_cast<std::size_t>(rival - solutions.data())].rms = rms_px_of(rival->T);
    estimate.status = ToolStatus::ok;
    if (rival != nullptr) {
      estimate.second_rms_px = rival->rms;
      if (rival->rms < options_.ambiguity_ratio * std::max(best->rms, 0.1)) {
        // Both explain the corners: let the previous pose decide, or say so.
        estimate.status = ToolStatus::ambiguous;
        if (previous_[t]) {
          const double a_best = rotation_angle_rad(best->T, *previous_[t]);
          const double a_rival = rotation_angle_rad(rival->T, *previous_[t]);
          if (a_best <= options_.history_max_angle_rad && a_rival >= 2 * a_best) {
            estimate.status = ToolStatus::ok;
          } else if (a_rival <= options_.history_max_angle_rad && a_best >= 2 * a_rival) {
            std::swap(best, rival);
            estimate.status = ToolStatus::ok;
          }
        }
      }
    }
    estimate.T_camera_tool = best->T;
    estimate.rms_px = best->rms;
    if (estimate.status == ToolStatus::ok) {
      previous_[t] = best->T;
      if (options_.filter) estimate.T_camera_tool = filters_[t].update(best->T, stamp);
    } else {
      filters_[t].reset();
    }
    out.tools.push_back(estimate);
  }

  // The TrackingFrame: camera-relative, or relative to the dynamic reference frame.
  out.tracking.stamp = stamp;
  std::optional<Rigid3> T_camera_reference;
  if (options_.reference) {
    out.tracking.tracker = FrameId{*options_.reference};
    for (const ToolEstimate& e : out.tools) {
      if (e.tool.name == *options_.reference && e.status == ToolStatus::ok) T_camera_reference = e.T_camera_tool;
    }
  } else {
    out.tracking.tracker = FrameId{"Camera"};
  }
  for (const ToolEstimate& e : out.tools) {
    if (options_.reference && e.tool.name == *options_.reference) continue;
    ToolPose pose{e.tool, Rigid3::Identity(), e.status, 0.0};
    if (e.status == ToolStatus::ok) {
      if (options_.reference && !T_camera_reference) {
        pose.status = ToolStatus::missing;  // no reference, no pose relative to it
      } else {
        pose.T_tracker_tool = options_.reference ? Rigid3(T_camera_reference->inverse() * e.T_camera_tool) : e.T_camera_tool;
      }
    }
    out.tracking.tools.push_back(pose);
  }
  return out;
}

}  // namespace ignav::tracking
