// SPDX-License-Identifier: BSD-3-Clause
// A simulated camera: pinhole with Brown-Conrady distortion, rendering printed patterns (ArUco
// markers and checkerboards) lying on planes at known poses, with supersampled
// anti-aliasing, optional defocus and motion blur, exposure changes and sensor noise. What it draws
// and the ground truth it reports come from the same projection model, which is OpenCV's.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "ignav/core/frames.hpp"
#include "ignav/core/result.hpp"
#include "ignav/io/camera_io.hpp"
#include "ignav/tracking/calibration_check.hpp"

namespace ignav::sim {

/// Pinhole intrinsics with OpenCV's 5-term distortion (k1, k2, p1, p2, k3). Frame "Camera": x right,
/// y down, z forward (OpenCV's), millimetres.
struct PinholeCamera {
  int width = 640;
  int height = 480;
  double fx = 554.3;
  double fy = 554.3;
  double cx = 319.5;
  double cy = 239.5;
  std::array<double, 5> distortion{0, 0, 0, 0, 0};

  /// A laptop webcam: the given size, about 60 degrees horizontal field of view, mild barrel distortion.
  [[nodiscard]] static PinholeCamera webcam(int width = 640, int height = 480, double horizontal_fov_deg = 60.0);
  /// Distorted pixel of a point in the camera frame (z > 0).
  [[nodiscard]] Eigen::Vector2d project(const Eigen::Vector3d& p_camera) const;
  [[nodiscard]] io::CameraIntrinsics intrinsics() const;
  [[nodiscard]] cv::Mat K() const;
  [[nodiscard]] cv::Mat D() const;
};

/// A flat printed sheet: texture (8-bit grey) covering width_mm x height_mm, in the sheet's frame:
/// origin at the texture centre, x right and y up in the printed image, z out of the paper.
struct PrintedSheet {
  cv::Mat texture;
  double width_mm = 0.0;
  double height_mm = 0.0;
  Rigid3 T_world_sheet = Rigid3::Identity();
  /// Named points on the sheet for ground truth (marker corners, board corners), sheet frame mm.
  std::vector<Eigen::Vector3d> p_sheet_points;
  std::vector<int> point_ids;  ///< e.g. marker id * 4 + corner, or the board's corner index
};

/// One ArUco marker of `size_mm` (the black square) with a white quiet zone of one cell around it.
/// Ground-truth points are its four corners in OpenCV's order (top-left, top-right, bottom-right,
/// bottom-left as printed), ids marker_id * 4 + k. invalid_argument for an unknown dictionary or id.
[[nodiscard]] Result<PrintedSheet> aruco_marker_sheet(const std::string& dictionary, int marker_id, double size_mm,
                                                      const Rigid3& T_world_sheet);
/// A checkerboard with `inner_cols` x `inner_rows` inner corners, squares of square_mm, a white margin
/// of one square. Ground-truth points: the inner corners, row by row from the top-left (OpenCV's
/// findChessboardCorners order for an upright board), ids 0..n-1.
[[nodiscard]] Result<PrintedSheet> checkerboard_sheet(int inner_cols, int inner_rows, double square_mm,
                                                      const Rigid3& T_world_sheet);

/// A grid of black circles on white (diameter `diameter_fraction` of the spacing), laid out as
/// tracking::circle_grid_points (symmetric, or asymmetric with rows shifted half a pitch), with a
/// white margin of one spacing. Ground-truth points: the circles' centres in that order, ids 0..n-1
/// (a tilted circle's image is an ellipse whose centre lies a little off the centre's image: the
/// truth is the centre's projection). invalid_argument for fewer than 3x3 (2x3 asymmetric) circles,
/// a spacing that is not positive, circles that would touch.
[[nodiscard]] Result<PrintedSheet> circle_grid_sheet(int cols, int rows, double spacing_mm, bool asymmetric, const Rigid3& T_world_sheet,
                                                     double diameter_fraction = 0.5);

/// A ChArUco board as OpenCV 4.6 draws it (cv::aruco::CharucoBoard: squares_x by squares_y squares,
/// the top-left one black, markers of `dictionary` with ids 0, 1, ... in the white squares row by
/// row), with a white margin of one square. Ground-truth points: the inner chessboard corners with
/// OpenCV's ChArUco ids (row by row from the top-left, (squares_x-1)*(squares_y-1) of them).
/// invalid_argument for fewer than 2x2 squares, a marker not smaller than the square, an unknown
/// dictionary or one with too few markers for the board.
[[nodiscard]] Result<PrintedSheet> charuco_board_sheet(int squares_x, int squares_y, double square_mm, double marker_mm,
                                                       const std::string& dictionary, const Rigid3& T_world_sheet);

/// invalid_argument for an unknown dictionary or id, equal ids, or markers whose quiet zones would
/// touch (distance below 1.5 marker edges).
/// The printed check pattern (tracking::CheckPattern) as a sheet.
[[nodiscard]] Result<PrintedSheet> check_pattern_sheet(const tracking::CheckPattern& pattern, const Rigid3& T_world_sheet);

struct RenderOptions {
  int supersampling = 3;           ///< samples per pixel side (anti-aliasing)
  double defocus_sigma_px = 0.0;   ///< Gaussian blur of the optics
  double noise_sigma = 2.0;        ///< sensor noise, grey levels
  double gain = 1.0;               ///< exposure: out = gain * radiance + offset
  double offset = 0.0;
  std::uint8_t background = 110;   ///< mean grey of the textured background
  std::uint32_t seed = 1;
};

/// Ground truth of one rendered image.
struct RenderedPoint {
  std::size_t sheet = 0;
  int id = 0;
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();  ///< distorted, OpenCV convention (pixel centres at integers)
  bool visible = false;                             ///< inside the image and in front of the camera
};

struct RenderedImage {
  cv::Mat image;  ///< CV_8UC1
  std::vector<RenderedPoint> points;
  std::vector<Rigid3> T_camera_sheet;  ///< per sheet (at the middle of the exposure)
};

/// How a calibration protocol holds a board in front of the camera: facing it, tilted, at
/// distances where the board spans about `fill` of the image's width, anywhere over the image.
struct BoardPoseSpread {
  double tilt = 1.0;    ///< the rotation vector (pi, 0, 0), facing the lens, moved by up to +-tilt/2 rad in x and y (+-0.15 in z)
  double fill = 0.55;   ///< the board's width as a fraction of the image's at the middle distance
  double depth = 0.6;   ///< distance varies by a factor 1 +- depth/2
  double across = 0.9;  ///< centre anywhere within +-across/2 of the image's width and height
};
/// A pose T_camera_board drawn from `rng`; check that the board stays in the image with
/// all_points_inside before using the view (and draw again when not).
[[nodiscard]] Rigid3 sample_board_pose(const PinholeCamera& camera, double board_width_mm, const BoardPoseSpread& spread, std::mt19937& rng);
/// True when every ground-truth point of the image is visible, margin_px or more inside its edges.
[[nodiscard]] bool all_points_inside(const RenderedImage& shot, const PinholeCamera& camera, double margin_px = 10);

class CameraRenderer {
 public:
  /// invalid_argument for a non-positive size or focal length, or supersampling outside 1..8.
  [[nodiscard]] static Result<CameraRenderer> create(const PinholeCamera& camera, const RenderOptions& options = {});

  /// Renders the sheets seen from T_camera_world. With T_camera_world_end, the camera moves during
  /// the exposure (motion blur): each subsample sees the pose at its own time.
  [[nodiscard]] RenderedImage render(const std::vector<PrintedSheet>& sheets, const Rigid3& T_camera_world,
                                     const std::optional<Rigid3>& T_camera_world_end = std::nullopt);
  [[nodiscard]] const PinholeCamera& camera() const { return camera_; }

 private:
  CameraRenderer(const PinholeCamera& camera, const RenderOptions& options);
  PinholeCamera camera_;
  RenderOptions options_;
  std::vector<Eigen::Vector3f> rays_;  ///< per subsample, undistorted direction (x, y, 1)
  cv::Mat background_pixels_;          ///< per pixel: the static textured wall behind everything
  std::uint64_t frame_ = 0;
};

/// One view of a board as a calibration protocol takes it: a pose drawn from `spread`, rendered,
/// and drawn again while some of the board's points fall outside the image (all_points_inside).
struct BoardView {
  Rigid3 T_camera_board = Rigid3::Identity();
  RenderedImage shot;
  int poses_drawn = 0;  ///< this view's draws, the accepted one included
};
/// invalid_argument when max_poses draws in a row leave the board outside the image (it does not
/// fit at this size and field of view).
[[nodiscard]] Result<BoardView> render_board_view(CameraRenderer& renderer, const PinholeCamera& camera, const PrintedSheet& board,
                                                  const BoardPoseSpread& spread, std::mt19937& rng, int max_poses = 100);

}  // namespace ignav::sim
