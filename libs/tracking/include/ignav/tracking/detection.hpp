// SPDX-License-Identifier: BSD-3-Clause
// Finding printed patterns in images: ArUco markers and checkerboard corners (OpenCV 4.6).
#pragma once

#include <array>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "ignav/core/result.hpp"

namespace ignav::tracking {

/// One detected marker.
struct MarkerObservation {
  int id = 0;
  std::array<Eigen::Vector2d, 4> corners_px;  ///< OpenCV's order: top-left, top-right, bottom-right, bottom-left
};

struct MarkerDetectionOptions {
  /// Sub-pixel refinement of each marker's corners from its four edges: along each side, the edge
  /// is located where the intensity crosses halfway between the black border and the white quiet
  /// zone (a point that blur does not move), a line is fitted to each side (in undistorted pixels
  /// when the camera is given, so that lens distortion does not bend it) and adjacent lines are
  /// intersected. Corner-based refinement (cornerSubPix) is biased towards the inside of an
  /// L-shaped corner under blur by a few tenths of a pixel; edges are not.
  bool refine_corners = true;
  /// OpenCV 4.6's "aruco3" strategy: candidates are searched in a copy of the image shrunk so that
  /// the smallest marker that is wanted (min_marker_fraction of the image's larger side) is about
  /// 16 px, and refined back at full resolution. Faster when markers are large in the image; a
  /// marker smaller than min_marker_fraction is not found. (OpenCV's default canonical size, 32 px,
  /// loses oblique markers that the classic search finds; see docs/benchmarks.md.)
  bool aruco3 = false;
  double min_marker_fraction = 0.02;
};

/// A detector for one dictionary, reused from frame to frame (its parameters are built once).
class MarkerDetector {
 public:
  /// invalid_argument for an unknown dictionary or a min_marker_fraction outside [0, 1).
  /// With K and distortion (OpenCV order), sides are fitted as straight lines in undistorted pixels.
  [[nodiscard]] static Result<MarkerDetector> create(const std::string& dictionary, const MarkerDetectionOptions& options = {},
                                                     const cv::Mat& K = {}, const cv::Mat& distortion = {});
  /// Every marker in an 8-bit grey image, or only those inside `roi` (corners still in full-image
  /// pixels). The image is thresholded at OpenCV's scales (adaptive windows of 3, 13 and 23 px), or
  /// only at those up to `max_threshold_window_px` where the markers' size is known (0: all).
  /// invalid_argument for an empty or non-grey image, a window outside it, or a maximum below 3.
  [[nodiscard]] Result<std::vector<MarkerObservation>> detect(const cv::Mat& grey, const std::optional<cv::Rect>& roi = {},
                                                              int max_threshold_window_px = 0) const;
  /// Cells along a marker's side: its bits plus the black border on both sides.
  [[nodiscard]] int cells_per_side() const;

 private:
  struct Impl;
  explicit MarkerDetector(std::shared_ptr<const Impl> impl) : impl_(std::move(impl)) {}
  std::shared_ptr<const Impl> impl_;
};

/// 8-bit grey view of a grey, BGR or BGRA image (no copy for grey). invalid_argument otherwise.
[[nodiscard]] Result<cv::Mat> to_grey(const cv::Mat& image);

/// Every marker of `dictionary` in an 8-bit grey or colour image. invalid_argument for an unknown
/// dictionary or an empty or non-8-bit image.
[[nodiscard]] Result<std::vector<MarkerObservation>> detect_markers(const cv::Mat& image, const std::string& dictionary,
                                                                   const MarkerDetectionOptions& options = {});

/// A ChArUco board as OpenCV 4.6 defines it (see sim::charuco_board_sheet).
struct CharucoBoardSpec {
  int squares_x = 0;
  int squares_y = 0;
  double square_mm = 0.0;
  double marker_mm = 0.0;
  std::string dictionary = "DICT_4X4_50";
};

/// The ChArUco corners seen in one image: ids, sub-pixel positions and their board coordinates
/// (OpenCV's board frame: origin at the top-left corner, x right, y down in the print, z = 0).
struct CharucoCorners {
  std::vector<int> ids;
  std::vector<Eigen::Vector2d> pixels;
  std::vector<Eigen::Vector3d> p_board_mm;
  int markers = 0;  ///< markers of the board that were detected
};

/// Detects the board's markers, interpolates its chessboard corners between them and refines them.
/// invalid_argument for a bad spec or image; not_found when no corner could be placed (fewer than
/// two markers of the board seen, or none adjacent to a corner).
[[nodiscard]] Result<CharucoCorners> detect_charuco(const cv::Mat& image, const CharucoBoardSpec& board);

/// The inner corners of a checkerboard with `inner_cols` x `inner_rows` of them, refined to
/// sub-pixel accuracy, in OpenCV's order (row by row). not_found when the board is not (fully) seen.
[[nodiscard]] Result<std::vector<Eigen::Vector2d>> detect_checkerboard(const cv::Mat& image, int inner_cols, int inner_rows);

/// The centres of a grid of circles (OpenCV's findCirclesGrid: blobs, then the grid through
/// them), `cols` x `rows` of them, symmetric or asymmetric (each row shifted half a pitch), dark
/// circles on a light board or light on dark, in the order circle_grid_points lays them out.
/// invalid_argument for a grid smaller than 3x3 (2x3 asymmetric) or a bad image; not_found, saying
/// how many blobs were seen, when the whole grid is not.
[[nodiscard]] Result<std::vector<Eigen::Vector2d>> detect_circle_grid(const cv::Mat& image, int cols, int rows, bool asymmetric);

/// The circles' centres in the board's frame (mm, z = 0), in detect_circle_grid's order: row by
/// row, (c s, r s) for a symmetric grid; ((2 c + r mod 2) s, r s) for an asymmetric one (s the
/// distance between neighbouring rows, half a row's pitch).
[[nodiscard]] std::vector<Eigen::Vector3d> circle_grid_points(int cols, int rows, double spacing_mm, bool asymmetric);

}  // namespace ignav::tracking
