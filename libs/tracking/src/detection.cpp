// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/tracking/detection.hpp"

#include <cmath>

#include <fmt/format.h>
#include <opencv2/aruco.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "ignav/sim/opencv_dictionary.hpp"

namespace ignav::tracking {
Result<cv::Mat> to_grey(const cv::Mat& image) {
  if (image.empty() || image.depth() != CV_8U || (image.channels() != 1 && image.channels() != 3 && image.channels() != 4)) {
    return fail(Errc::invalid_argument, "expected an 8-bit grey or colour image");
  }
  if (image.channels() == 1) return image;
  cv::Mat grey;
  cv::cvtColor(image, grey, image.channels() == 3 ? cv::COLOR_BGR2GRAY : cv::COLOR_BGRA2GRAY);
  return grey;
}

struct MarkerDetector::Impl {
  cv::Ptr<cv::aruco::Dictionary> dictionary;
  cv::Ptr<cv::aruco::DetectorParameters> params;
  MarkerDetectionOptions options;
};

Result<MarkerDetector> MarkerDetector::create(const std::string& dictionary, const MarkerDetectionOptions& options) {
  const auto id = sim::opencv_dictionary(dictionary);
  if (!id) return fail(Errc::invalid_argument, fmt::format("unknown ArUco dictionary '{}'", dictionary));
  if (!(options.min_marker_fraction >= 0 && options.min_marker_fraction < 1)) {
    return fail(Errc::invalid_argument, fmt::format("min_marker_fraction {} must be in [0, 1)", options.min_marker_fraction));
  }
  auto impl = std::make_shared<Impl>();
  impl->dictionary = cv::aruco::getPredefinedDictionary(*id);
  impl->params = cv::aruco::DetectorParameters::create();
  impl->params->cornerRefinementMethod = cv::aruco::CORNER_REFINE_NONE;  // refined below, per marker size
  if (options.aruco3) {
    impl->params->useAruco3Detection = true;
    impl->params->minMarkerLengthRatioOriginalImg = static_cast<float>(options.min_marker_fraction);
    impl->params->minSideLengthCanonicalImg = 16;
  }
  impl->options = options;
  return MarkerDetector(std::move(impl));
}

Result<std::vector<MarkerObservation>> MarkerDetector::detect(const cv::Mat& grey, const std::optional<cv::Rect>& roi) const {
  if (grey.empty() || grey.type() != CV_8UC1) return fail(Errc::invalid_argument, "expected an 8-bit grey image");
  const cv::Rect full(0, 0, grey.cols, grey.rows);
  const cv::Rect window = roi.value_or(full);
  if (window.width <= 0 || window.height <= 0 || (window & full) != window) {
    return fail(Errc::invalid_argument, fmt::format("search window {}x{} at ({}, {}) is not inside the {}x{} image", window.width,
                                                    window.height, window.x, window.y, grey.cols, grey.rows));
  }
  std::vector<std::vector<cv::Point2f>> corners;
  std::vector<int> ids;
  cv::aruco::detectMarkers(grey(window), impl_->dictionary, corners, ids, impl_->params);
  const int cells = impl_->dictionary->markerSize + 2;
  std::vector<MarkerObservation> out;
  out.reserve(ids.size());
  for (std::size_t i = 0; i < ids.size(); ++i) {
    for (auto& c : corners[i]) c += cv::Point2f(static_cast<float>(window.x), static_cast<float>(window.y));
    if (impl_->options.refine_corners) {
      // The window must stay inside one cell of the marker: a quarter of a cell, at least 2 px.
      const double side = std::sqrt(std::abs(cv::contourArea(corners[i])));
      const int half = std::max(2, static_cast<int>(side / cells / 4));
      cv::cornerSubPix(grey, corners[i], cv::Size(half, half), cv::Size(-1, -1),
                       cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 30, 0.01));
    }
    MarkerObservation m;
    m.id = ids[i];
    for (std::size_t k = 0; k < 4; ++k) m.corners_px[k] = Eigen::Vector2d(corners[i][k].x, corners[i][k].y);
    out.push_back(m);
  }
  return out;
}

Result<std::vector<MarkerObservation>> detect_markers(const cv::Mat& image, const std::string& dictionary,
                                                     const MarkerDetectionOptions& options) {
  auto detector = MarkerDetector::create(dictionary, options);
  if (!detector) return std::unexpected(detector.error());
  auto grey = to_grey(image);
  if (!grey) return std::unexpected(grey.error());
  return detector->detect(*grey);
}

Result<std::vector<Eigen::Vector2d>> detect_checkerboard(const cv::Mat& image, int inner_cols, int inner_rows) {
  if (inner_cols < 2 || inner_rows < 2) {
    return fail(Errc::invalid_argument, fmt::format("a checkerboard has at least 2x2 inner corners, got {}x{}", inner_cols, inner_rows));
  }
  auto grey = to_grey(image);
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
