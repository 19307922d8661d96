// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/tracking/tracker_view.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <string>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace ignav::tracking {
namespace {

/// Distinct colours for tools, BGR.
const std::array<cv::Scalar, 6> kToolColours{cv::Scalar(40, 215, 255), cv::Scalar(255, 170, 60), cv::Scalar(120, 230, 90),
                                             cv::Scalar(230, 110, 230), cv::Scalar(80, 140, 255), cv::Scalar(200, 200, 90)};
const cv::Scalar kNoTool(150, 150, 150);

}  // namespace

cv::Mat draw_tracker_view(const cv::Mat& image, const MarkerFrame& frame, const std::vector<io::ToolDefinition>& tools,
                          const io::CameraIntrinsics& camera, const TrackerViewOptions& options) {
  if (image.empty()) return {};
  const double scale = image.cols > options.max_width ? static_cast<double>(options.max_width) / image.cols : 1.0;
  cv::Mat small;
  if (scale < 1.0) {
    cv::resize(image, small, cv::Size(), scale, scale, cv::INTER_AREA);
  } else {
    small = image.clone();
  }
  cv::Mat view;
  if (small.channels() == 1) {
    cv::cvtColor(small, view, cv::COLOR_GRAY2BGR);
  } else if (small.channels() == 4) {
    cv::cvtColor(small, view, cv::COLOR_BGRA2BGR);
  } else {
    view = small;
  }
  std::map<int, std::size_t> tool_of;
  for (std::size_t t = 0; t < tools.size(); ++t)
    for (const auto& m : tools[t].markers) tool_of[m.id] = t;
  const auto colour_of = [&](std::size_t t) { return kToolColours[t % kToolColours.size()]; };
  const double font = 0.35;
  for (const MarkerObservation& m : frame.markers) {
    const auto it = tool_of.find(m.id);
    const cv::Scalar colour = it == tool_of.end() ? kNoTool : colour_of(it->second);
    std::vector<cv::Point> outline;
    for (const auto& c : m.corners_px) outline.emplace_back(static_cast<int>(std::lround(c.x() * scale)), static_cast<int>(std::lround(c.y() * scale)));
    cv::polylines(view, outline, true, colour, 1, cv::LINE_AA);
    cv::circle(view, outline[0], 2, colour, cv::FILLED, cv::LINE_AA);  // the marker's first corner: which way up it is
    cv::Point centre(0, 0);
    for (const auto& p : outline) centre += p;
    centre = cv::Point(centre.x / 4, centre.y / 4);
    // The id on a dark halo, readable over the marker's own black and white.
    cv::putText(view, std::to_string(m.id), centre + cv::Point(-5, 4), cv::FONT_HERSHEY_SIMPLEX, font, cv::Scalar(0, 0, 0), 3, cv::LINE_AA);
    cv::putText(view, std::to_string(m.id), centre + cv::Point(-5, 4), cv::FONT_HERSHEY_SIMPLEX, font, colour, 1, cv::LINE_AA);
  }
  // Each tracked tool's axes, projected with the camera's distortion (in the full image's pixels).
  cv::Mat K = (cv::Mat_<double>(3, 3) << camera.K(0, 0), camera.K(0, 1), camera.K(0, 2), camera.K(1, 0), camera.K(1, 1), camera.K(1, 2), 0, 0, 1);
  cv::Mat D(1, static_cast<int>(camera.distortion.size()), CV_64F);
  for (std::size_t i = 0; i < camera.distortion.size(); ++i) D.at<double>(0, static_cast<int>(i)) = camera.distortion[i];
  for (std::size_t t = 0; t < frame.tools.size() && t < tools.size(); ++t) {
    const ToolEstimate& e = frame.tools[t];
    if (e.status != ToolStatus::ok) continue;
    const Rigid3& T = e.T_camera_tool;
    std::vector<cv::Point3d> axes{{0, 0, 0}, {options.axis_mm, 0, 0}, {0, options.axis_mm, 0}, {0, 0, options.axis_mm}};
    std::vector<cv::Point3d> in_camera;
    bool in_front = true;
    for (const auto& a : axes) {
      const Eigen::Vector3d p = T * Eigen::Vector3d(a.x, a.y, a.z);
      in_front = in_front && p.z() > 1.0;
      in_camera.emplace_back(p.x(), p.y(), p.z());
    }
    if (!in_front) continue;
    std::vector<cv::Point2d> pixels;
    cv::projectPoints(in_camera, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K, D, pixels);
    const auto at = [&](std::size_t i) { return cv::Point(static_cast<int>(std::lround(pixels[i].x * scale)), static_cast<int>(std::lround(pixels[i].y * scale))); };
    const std::array<cv::Scalar, 3> rgb{cv::Scalar(60, 60, 255), cv::Scalar(80, 220, 80), cv::Scalar(255, 120, 60)};
    for (std::size_t a = 0; a < 3; ++a) cv::arrowedLine(view, at(0), at(a + 1), rgb[a], 2, cv::LINE_AA, 0, 0.2);
    cv::putText(view, tools[t].name, at(0) + cv::Point(6, -6), cv::FONT_HERSHEY_SIMPLEX, 0.4, cv::Scalar(0, 0, 0), 3, cv::LINE_AA);
    cv::putText(view, tools[t].name, at(0) + cv::Point(6, -6), cv::FONT_HERSHEY_SIMPLEX, 0.4, colour_of(t), 1, cv::LINE_AA);
  }
  return view;
}

cv::Mat tracker_view_placeholder(const std::string& text, int width, int height) {
  cv::Mat view(std::max(16, height), std::max(16, width), CV_8UC3, cv::Scalar(48, 40, 36));
  cv::putText(view, text, cv::Point(10, view.rows / 2), cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(220, 220, 220), 1, cv::LINE_AA);
  return view;
}

namespace {
std::shared_ptr<const std::string> encode_jpeg(const cv::Mat& view) {
  std::vector<std::uint8_t> bytes;
  if (view.empty() || !cv::imencode(".jpg", view, bytes, {cv::IMWRITE_JPEG_QUALITY, 80})) return nullptr;
  return std::make_shared<const std::string>(bytes.begin(), bytes.end());
}
}  // namespace

TrackerViewFeed::TrackerViewFeed(std::vector<io::ToolDefinition> tools, io::CameraIntrinsics camera, std::chrono::milliseconds period,
                                 TrackerViewOptions options)
    : tools_(std::move(tools)), camera_(std::move(camera)), period_(period), options_(options),
      jpeg_(encode_jpeg(tracker_view_placeholder("waiting for the camera"))) {}

void TrackerViewFeed::observe(const cv::Mat& image, const MarkerFrame& frame) {
  const auto now = std::chrono::steady_clock::now();
  if (views_ > 0 && now - last_ < period_) return;
  last_ = now;
  auto encoded = encode_jpeg(draw_tracker_view(image, frame, tools_, camera_, options_));
  if (!encoded) return;
  std::lock_guard lock(mutex_);
  jpeg_ = std::move(encoded);
  ++views_;
}

std::shared_ptr<const std::string> TrackerViewFeed::jpeg() const {
  std::lock_guard lock(mutex_);
  return jpeg_;
}

std::size_t TrackerViewFeed::views() const {
  std::lock_guard lock(mutex_);
  return views_;
}

}  // namespace ignav::tracking
