// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/tracking/detection.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>

#include <Eigen/Eigenvalues>
#include <Eigen/LU>

#include <fmt/format.h>
#include <opencv2/aruco.hpp>
#include <opencv2/aruco/charuco.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>

#include "ignav/tracking/aruco_dictionary.hpp"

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
  cv::Mat K, D;  ///< empty: lines are fitted in image pixels
};

namespace {

/// Whether a bilinear sample at (x, y) reads only pixels of the image.
bool inside(const cv::Mat& grey, double x, double y) {
  return x >= 0 && y >= 0 && std::floor(x) + 1 < grey.cols && std::floor(y) + 1 < grey.rows;
}

/// Bilinear sample at a point known to be inside (x, y >= 0 and one pixel short of the far edges).
double sample_inside(const cv::Mat& grey, double x, double y) {
  const int x0 = static_cast<int>(x), y0 = static_cast<int>(y);
  const double ax = x - x0, ay = y - y0;
  const std::uint8_t* r0 = grey.ptr<std::uint8_t>(y0) + x0;
  const std::uint8_t* r1 = r0 + grey.step[0];
  return (1 - ay) * ((1 - ax) * r0[0] + ax * r0[1]) + ay * ((1 - ax) * r1[0] + ax * r1[1]);
}

struct Line {
  Eigen::Vector2d point;
  Eigen::Vector2d direction;  ///< unit
};

/// Refines the four corners of one marker (`cells` across, border included) from its edges.
/// Returns false (corners untouched) when a side has too few usable edge samples.
bool refine_by_edges(const cv::Mat& grey, std::array<cv::Point2f, 4>& corners, int cells, const cv::Mat& K, const cv::Mat& D) {
  const double step = 0.5;
  constexpr double kMinReach = 1.5;
  double largest_cell = 0;
  int refined_sides = 0;
  std::array<Line, 4> lines;
  std::array<bool, 4> fitted{};       // sides whose line comes from edge points
  std::vector<cv::Point2f> edges;     // the edge points of all fitted sides, then undistorted at once
  std::array<std::size_t, 5> side_begin{};  // side k's points are edges[side_begin[k], side_begin[k + 1])
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();
  for (const auto& c : corners) centre += Eigen::Vector2d(c.x, c.y) / 4.0;
  for (std::size_t side = 0; side < 4; ++side) {
    const Eigen::Vector2d a(corners[side].x, corners[side].y);
    const Eigen::Vector2d b(corners[(side + 1) % 4].x, corners[(side + 1) % 4].y);
    const double length = (b - a).norm();
    if (length < 8) return false;
    const Eigen::Vector2d along = (b - a) / length;
    Eigen::Vector2d normal(-along.y(), along.x());
    if (normal.dot(0.5 * (a + b) - centre) < 0) normal = -normal;  // outward: dark inside, white outside
    // The cell as seen across this side (foreshortening makes it differ from side to side): the
    // profile must stay inside the black border and the white quiet zone, each one cell wide.
    double across = 0;
    for (const auto& c : corners) across = std::max(across, (a - Eigen::Vector2d(c.x, c.y)).dot(normal));
    const double cell = across / cells;
    largest_cell = std::max(largest_cell, cell);
    const double reach = std::min(0.65 * cell, 6.0);
    side_begin[side] = edges.size();
    if (reach < kMinReach) {
      // Too foreshortened across this side for a clean profile: keep the detector's line for it.
      edges.push_back(corners[side]);
      edges.push_back(corners[(side + 1) % 4]);
      continue;
    }
    ++refined_sides;
    fitted[side] = true;
    const std::size_t side_start = edges.size();
    const int samples = std::max(6, static_cast<int>(length / 1.5));
    constexpr int kMaxProfile = 64;
    std::array<double, kMaxProfile> profile{};
    const int n = std::min(kMaxProfile, static_cast<int>(2 * reach / step) + 1);
    const int quarter = std::max(2, n / 5);
    for (int i = 0; i <= samples; ++i) {
      // Keep clear of the corners, where the other side's edge bends the profile.
      const double t = 0.15 + 0.7 * i / samples;
      const Eigen::Vector2d base = a + t * (b - a);
      // The profile is a segment: inside the image when both its ends are.
      const Eigen::Vector2d first = base - reach * normal, last = base + (step * (n - 1) - reach) * normal;
      if (!inside(grey, first.x(), first.y()) || !inside(grey, last.x(), last.y())) continue;
      for (int k = 0; k < n; ++k) {
        const double d = -reach + step * k;
        profile[static_cast<std::size_t>(k)] = sample_inside(grey, base.x() + d * normal.x(), base.y() + d * normal.y());
      }
      double dark = 0, light = 0;
      for (int k = 0; k < quarter; ++k) {
        dark += profile[static_cast<std::size_t>(k)];
        light += profile[static_cast<std::size_t>(n - 1 - k)];
      }
      dark /= quarter;
      light /= quarter;
      if (light - dark < 20) continue;  // no clear edge here (glare, occlusion)
      const double mid = 0.5 * (dark + light);
      // The crossing nearest the profile's middle.
      double best = 1e9;
      for (int k = 0; k + 1 < n; ++k) {
        const double p0 = profile[static_cast<std::size_t>(k)], p1 = profile[static_cast<std::size_t>(k + 1)];
        if ((p0 - mid) * (p1 - mid) <= 0 && p1 != p0) {
          const double d = -reach + step * (k + (mid - p0) / (p1 - p0));
          if (std::abs(d) < std::abs(best)) best = d;
        }
      }
      if (std::abs(best) > reach) continue;
      const Eigen::Vector2d p = base + best * normal;
      edges.emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()));
    }
    if (edges.size() - side_start < 5) return false;
  }
  if (refined_sides == 0) return false;
  side_begin[4] = edges.size();
  if (!K.empty()) cv::undistortPoints(edges, edges, K, D, cv::noArray(), K);
  for (std::size_t side = 0; side < 4; ++side) {
    const auto begin = edges.begin() + static_cast<std::ptrdiff_t>(side_begin[side]), end = edges.begin() + static_cast<std::ptrdiff_t>(side_begin[side + 1]);
    if (!fitted[side]) {
      const Eigen::Vector2d p0(begin[0].x, begin[0].y), p1(begin[1].x, begin[1].y);
      lines[side] = Line{p0, (p1 - p0).normalized()};
      continue;
    }
    // Total least squares line through the edge points.
    Eigen::Vector2d mean = Eigen::Vector2d::Zero();
    for (auto e = begin; e != end; ++e) mean += Eigen::Vector2d(e->x, e->y);
    mean /= static_cast<double>(end - begin);
    Eigen::Matrix2d scatter = Eigen::Matrix2d::Zero();
    for (auto e = begin; e != end; ++e) {
      const Eigen::Vector2d q = Eigen::Vector2d(e->x, e->y) - mean;
      scatter += q * q.transpose();
    }
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(scatter);
    lines[side] = Line{mean, eig.eigenvectors().col(1)};
  }
  std::vector<cv::Point2f> refined;
  for (std::size_t k = 0; k < 4; ++k) {
    // Corner k lies where side k-1 (ending at it) meets side k (starting from it).
    const Line& l1 = lines[(k + 3) % 4];
    const Line& l2 = lines[k];
    Eigen::Matrix2d A;
    A << l1.direction, -l2.direction;
    if (std::abs(A.determinant()) < 1e-3) return false;
    const Eigen::Vector2d st = A.partialPivLu().solve(l2.point - l1.point);
    const Eigen::Vector2d c = l1.point + st(0) * l1.direction;
    refined.emplace_back(static_cast<float>(c.x()), static_cast<float>(c.y()));
  }
  if (!K.empty()) {
    // Back to distorted pixels: normalised rays through the undistorted corners, projected.
    std::vector<cv::Point3f> rays;
    const double fx = K.at<double>(0, 0), fy = K.at<double>(1, 1), cx = K.at<double>(0, 2), cy = K.at<double>(1, 2);
    for (const auto& c : refined) rays.emplace_back(static_cast<float>((c.x - cx) / fx), static_cast<float>((c.y - cy) / fy), 1.0f);
    std::vector<cv::Point2f> distorted;
    cv::projectPoints(rays, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K, D, distorted);
    refined = distorted;
  }
  for (std::size_t k = 0; k < 4; ++k) {
    // A refinement that moves a corner by more than a cell went wrong; keep the detection.
    if (std::hypot(refined[k].x - corners[k].x, refined[k].y - corners[k].y) > largest_cell) return false;
  }
  for (std::size_t k = 0; k < 4; ++k) corners[k] = refined[k];
  return true;
}

}  // namespace

Result<MarkerDetector> MarkerDetector::create(const std::string& dictionary, const MarkerDetectionOptions& options,
                                              const cv::Mat& K, const cv::Mat& distortion) {
  const auto id = opencv_dictionary(dictionary);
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
  if (!K.empty()) {
    if (K.rows != 3 || K.cols != 3) return fail(Errc::invalid_argument, "K must be 3x3");
    K.convertTo(impl->K, CV_64F);
    if (!distortion.empty()) distortion.convertTo(impl->D, CV_64F);
  }
  return MarkerDetector(std::move(impl));
}

int MarkerDetector::cells_per_side() const { return impl_->dictionary->markerSize + 2; }

Result<std::vector<MarkerObservation>> MarkerDetector::detect(const cv::Mat& grey, const std::optional<cv::Rect>& roi,
                                                              int max_threshold_window_px) const {
  if (grey.empty() || grey.type() != CV_8UC1) return fail(Errc::invalid_argument, "expected an 8-bit grey image");
  const cv::Rect full(0, 0, grey.cols, grey.rows);
  const cv::Rect window = roi.value_or(full);
  if (window.width <= 0 || window.height <= 0 || (window & full) != window) {
    return fail(Errc::invalid_argument, fmt::format("search window {}x{} at ({}, {}) is not inside the {}x{} image", window.width,
                                                    window.height, window.x, window.y, grey.cols, grey.rows));
  }
  if (max_threshold_window_px != 0 && max_threshold_window_px < impl_->params->adaptiveThreshWinSizeMin) {
    return fail(Errc::invalid_argument, fmt::format("threshold window {} px is below the smallest scale, {} px", max_threshold_window_px,
                                                    impl_->params->adaptiveThreshWinSizeMin));
  }
  cv::Ptr<cv::aruco::DetectorParameters> params = impl_->params;
  const bool capped = max_threshold_window_px != 0 && max_threshold_window_px < params->adaptiveThreshWinSizeMax;
  if (capped || window != full) {
    params = cv::makePtr<cv::aruco::DetectorParameters>(*impl_->params);
    if (capped) params->adaptiveThreshWinSizeMax = max_threshold_window_px;
    // OpenCV sizes the perimeter limits by the image it is given: in a window they are rescaled
    // to the whole image's, so a window accepts the markers (and rejects the specks) that the
    // whole image would.
    const double scale = static_cast<double>(std::max(full.width, full.height)) / std::max(window.width, window.height);
    params->minMarkerPerimeterRate *= scale;
    params->maxMarkerPerimeterRate *= scale;
  }
  std::vector<std::vector<cv::Point2f>> corners;
  std::vector<int> ids;
  cv::aruco::detectMarkers(grey(window), impl_->dictionary, corners, ids, params);
  const int cells = impl_->dictionary->markerSize + 2;
  std::vector<MarkerObservation> out;
  out.reserve(ids.size());
  for (std::size_t i = 0; i < ids.size(); ++i) {
    for (auto& c : corners[i]) c += cv::Point2f(static_cast<float>(window.x), static_cast<float>(window.y));
    if (impl_->options.refine_corners) {
      std::array<cv::Point2f, 4> c{corners[i][0], corners[i][1], corners[i][2], corners[i][3]};
      // A second pass samples along the sides found by the first; it matters only when the first
      // moved a corner by more than a pixel (its profiles were then off-centre). Measured on the
      // benchmark's frames: skipping it below 1 px changes the corner RMS by 0.005 px.
      const std::array<cv::Point2f, 4> before = c;
      if (refine_by_edges(grey, c, cells, impl_->K, impl_->D)) {
        double moved = 0;
        for (std::size_t k = 0; k < 4; ++k) moved = std::max(moved, static_cast<double>(cv::norm(c[k] - before[k])));
        if (moved > 1.0) refine_by_edges(grey, c, cells, impl_->K, impl_->D);
        for (std::size_t k = 0; k < 4; ++k) corners[i][k] = c[k];
      } else {
        // A marker too small for edge profiles: corner refinement, with a window inside one cell.
        const int half = std::max(2, static_cast<int>(std::sqrt(std::abs(cv::contourArea(corners[i]))) / cells / 4));
        cv::cornerSubPix(grey, corners[i], cv::Size(half, half), cv::Size(-1, -1),
                         cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 30, 0.01));
      }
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

Result<CharucoCorners> detect_charuco(const cv::Mat& image, const CharucoBoardSpec& spec) {
  const auto id = opencv_dictionary(spec.dictionary);
  if (!id) return fail(Errc::invalid_argument, fmt::format("unknown ArUco dictionary '{}'", spec.dictionary));
  if (spec.squares_x < 2 || spec.squares_y < 2 || !(spec.square_mm > 0) || !(spec.marker_mm > 0) || !(spec.marker_mm < spec.square_mm)) {
    return fail(Errc::invalid_argument, fmt::format("ChArUco board {}x{} squares of {} mm with {} mm markers: need at least 2x2 "
                                                    "squares and 0 < marker < square",
                                                    spec.squares_x, spec.squares_y, spec.square_mm, spec.marker_mm));
  }
  auto grey = to_grey(image);
  if (!grey) return std::unexpected(grey.error());
  const auto dict = cv::aruco::getPredefinedDictionary(*id);
  const auto board = cv::aruco::CharucoBoard::create(spec.squares_x, spec.squares_y, static_cast<float>(spec.square_mm),
                                                     static_cast<float>(spec.marker_mm), dict);
  std::vector<std::vector<cv::Point2f>> marker_corners;
  std::vector<int> marker_ids;
  cv::aruco::detectMarkers(*grey, dict, marker_corners, marker_ids);
  CharucoCorners out;
  const int board_markers = static_cast<int>(board->ids.size());
  out.markers = static_cast<int>(std::count_if(marker_ids.begin(), marker_ids.end(), [&](int m) { return m < board_markers; }));
  if (out.markers < 2) {
    return fail(Errc::not_found, fmt::format("{} markers of the {}x{} ChArUco board seen; at least 2 are needed", out.markers,
                                             spec.squares_x, spec.squares_y));
  }
  std::vector<cv::Point2f> corners;
  std::vector<int> ids;
  // Without a camera model the corners are placed by local homographies from the adjacent markers,
  // then refined by OpenCV (cornerSubPix on the chessboard's saddle points, which are unbiased).
  cv::aruco::interpolateCornersCharuco(marker_corners, marker_ids, *grey, board, corners, ids);
  if (ids.empty()) return fail(Errc::not_found, "no ChArUco corner could be placed between the markers seen");
  // OpenCV from 4.5.4 returns these corners shifted by +0.5 px: it converts between pixel
  // conventions around its cornerSubPix and gets it wrong (opencv/opencv#25539, fixed in 2026 by
  // opencv/opencv#28380). Its refinement window, sized per corner to stay clear of the markers,
  // is otherwise right, so the shift is undone rather than refining again (a fixed window that
  // reaches a marker's edge biases the saddle point). The test against rendered truth catches a
  // library whose behaviour differs.
#if CV_VERSION_MAJOR == 4 && CV_VERSION_MINOR <= 12
  for (auto& c : corners) c -= cv::Point2f(0.5f, 0.5f);
#endif
  for (std::size_t i = 0; i < ids.size(); ++i) {
    const cv::Point3f& p = board->chessboardCorners[static_cast<std::size_t>(ids[i])];
    out.ids.push_back(ids[i]);
    out.pixels.emplace_back(corners[i].x, corners[i].y);
    out.p_board_mm.emplace_back(p.x, p.y, 0.0);
  }
  return out;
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

Result<std::vector<Eigen::Vector2d>> detect_circle_grid(const cv::Mat& image, int cols, int rows, bool asymmetric) {
  if (cols < (asymmetric ? 2 : 3) || rows < 3)
    return fail(Errc::invalid_argument, fmt::format("a grid of circles has at least {}x3 of them, got {}x{}", asymmetric ? 2 : 3, cols, rows));
  auto grey = to_grey(image);
  if (!grey) return std::unexpected(grey.error());
  // Blobs from a few pixels across to a grid's share of the image; the convexity and inertia
  // filters keep ellipses (a tilted board) and drop the board's edges and specks.
  cv::SimpleBlobDetector::Params p;
  p.minArea = 12;
  p.maxArea = static_cast<float>(grey->total()) / static_cast<float>(cols * rows);
  p.filterByCircularity = false;
  p.filterByConvexity = true;
  p.minConvexity = 0.85f;
  p.filterByInertia = true;
  p.minInertiaRatio = 0.1f;
  p.minDistBetweenBlobs = 3;
  const int grid = asymmetric ? cv::CALIB_CB_ASYMMETRIC_GRID : cv::CALIB_CB_SYMMETRIC_GRID;
  std::vector<cv::Point2f> centres;
  std::size_t blobs = 0;
  for (const unsigned char colour : {0, 255}) {  // dark circles on a light board, then light on dark
    p.blobColor = colour;
    const auto detector = cv::SimpleBlobDetector::create(p);
    std::vector<cv::KeyPoint> seen;
    detector->detect(*grey, seen);
    blobs = std::max(blobs, seen.size());
    if (seen.size() < static_cast<std::size_t>(cols * rows)) continue;
    // The grid through the blobs by their neighbours first, then by clustering (which copes with
    // stronger perspective).
    for (const int flags : {grid, grid | cv::CALIB_CB_CLUSTERING})
      if (cv::findCirclesGrid(*grey, cv::Size(cols, rows), centres, flags, detector)) {
        std::vector<Eigen::Vector2d> out;
        for (const auto& c : centres) out.emplace_back(c.x, c.y);
        return out;
      }
  }
  return fail(Errc::not_found, fmt::format("no complete {}x{} {}grid of circles in the image ({} blobs seen)", cols, rows, asymmetric ? "asymmetric " : "", blobs));
}

std::vector<Eigen::Vector3d> circle_grid_points(int cols, int rows, double spacing_mm, bool asymmetric) {
  std::vector<Eigen::Vector3d> out;
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c)
      out.emplace_back((asymmetric ? 2 * c + r % 2 : c) * spacing_mm, r * spacing_mm, 0.0);
  return out;
}

}  // namespace ignav::tracking
