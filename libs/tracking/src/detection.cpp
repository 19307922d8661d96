// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/tracking/detection.hpp"

#include <cmath>

#include <fmt/format.h>
#include <opencv2/aruco.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "ignav/sim/opencv_dictionary.hpp"

namespace ignav::tracking {
namespace {

Result<cv::Mat> grey_of(const cv::Mat& image) {
  if (image.empty() || image.depth() != CV_8U || (image.channels() != 1 && image.channels() != 3 && image.channels() != 4)) {
    return fail(Errc::invalid_argument, "expected an 8-bit grey or colour image");
  }
  if (image.channels() == 1) return image;
  cv::Mat grey;
  cv::cvtColor(image, grey, image.channels() == 3 ? cv::COLOR_BGR2GRAY : cv::COLOR_BGRA2GRAY);
  return grey;
}

}  // namespace

Result<std::vector<MarkerObservation>> detect_markers(const cv::Mat& image, const std::string& dictionary,
                                                     const MarkerDetectionOptions& options) {
  const auto id = sim::opencv_dictionary(dictionary);
  if (!id) return fail(Errc::invalid_argument, fmt::format("unknown ArUco dictionary '{}'", dictionary));
  auto grey = grey_of(image);
  if (!grey) return std::unexpected(grey.error());
  const auto dict = cv::aruco::getPredefinedDictionary(*id);
  auto params = cv::aruco::DetectorParameters::create();
  params->cornerRefinementMethod = cv::aruco::CORNER_REFINE_NONE;  // refined below, per marker size
  std::vector<std::vector<cv::Point2f>> corners;
  std::vector<int> ids;
  cv::aruco::detectMarkers(*grey, dict, corners, ids, params);
  const int cells = dict->markerSize + 2;
  std::vector<MarkerObservation> out;
  for (std::size_t i = 0; i < ids.size(); ++i) {
    if (options.refine_corners) {
      // The window must stay inside one cell of the marker: a quarter of a cell, at least 2 px.
      const double side = std::sqrt(std::abs(cv::contourArea(corners[i])));
      const int window = std::max(2, static_cast<int>(side / cells / 4));
      cv::cornerSubPix(*grey, corners[i], cv::Size(window, window), cv::Size(-1, -1),
                       cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 30, 0.01));
    }
    MarkerObservation m;
    m.id = ids[i];
    for (std::size_t k = 0; k < 4; ++k) m.corners_px[k] = Eigen::Vector2d(corners[i][k].x, corners[i][k].y);
    out.push_back(m);
  }
  return out;
}

Result<std::vector<Eigen::Vector2d>> detect_checkerboard(const cv::Mat& image, int inner_cols, int inner_rows) {
  if (inner_cols < 2 || inner_rows < 2) {
    return fail(Errc::invalid_argument, fmt::format("a checkerboard has at least 2x2 inner corners, got {}x{}", inner_cols, inner_rows));
  }
  auto grey = grey_of(image);
  if (!grey) return std::unexpected(grey.error());
  std::vector<cv::Point2f> corners;
  const bool found = cv::findChessboardCorners(*grey, cv::Size(inner_cols, inner_rows), corners,
                                               cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE);
  if (!found) {
    return fail(Errc::not_found, fmt::format("no complete {}x{} checkerboard in the image ({} corners seen)", inner_cols,
                                             inner_rows, corners.size()));
  }
  // Refine within a window of about a third of the smallest square seen.
  double square = 1e9;
  for (int r = 0; r < inner_rows; ++r) {
    for (int c = 0; c + 1 < inner_cols; ++c) {
      const auto& a = corners[static_cast<std::size_t>(r * inner_cols + c)];
      const auto& b = corners[static_cast<std::size_t>(r * inner_cols + c + 1)];
      square = std::min(square, static_cast<double>(std::hypot(a.x - b.x, a.y - b.y)));
    }
  }
  const int window = std::clamp(static_cast<int>(square / 3), 2, 11);
  cv::cornerSubPix(*grey, corners, cv::Size(window, window), cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 50, 1e-3));
  std::vector<Eigen::Vector2d> out;
  for (const auto& c : corners) out.emplace_back(c.x, c.y);
  return out;
}

}  // namespace ignav::tracking
