// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/sim/simulated_camera.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>

#include <fmt/format.h>
#include <opencv2/aruco.hpp>
#include <opencv2/aruco/charuco.hpp>
#include <opencv2/imgproc.hpp>

#include "ignav/core/rigid.hpp"
#include "ignav/io/tool_io.hpp"
#include "ignav/tracking/aruco_dictionary.hpp"

namespace ignav::sim {
namespace {

/// Smooth value noise in [-1, 1] on an integer lattice (for the background).
float value_noise(float x, float y, std::uint32_t seed) {
  const auto hash = [seed](int i, int j) {
    std::uint32_t h = static_cast<std::uint32_t>(i) * 374761393u + static_cast<std::uint32_t>(j) * 668265263u + seed * 2246822519u;
    h = (h ^ (h >> 13)) * 1274126177u;
    return static_cast<float>(h ^ (h >> 16)) / 4294967295.0f * 2.0f - 1.0f;
  };
  const float fx = std::floor(x), fy = std::floor(y);
  const int i = static_cast<int>(fx), j = static_cast<int>(fy);
  float tx = x - fx, ty = y - fy;
  tx = tx * tx * (3 - 2 * tx);
  ty = ty * ty * (3 - 2 * ty);
  const float a = hash(i, j) + tx * (hash(i + 1, j) - hash(i, j));
  const float b = hash(i, j + 1) + tx * (hash(i + 1, j + 1) - hash(i, j + 1));
  return a + ty * (b - a);
}

float bilinear(const cv::Mat& t, float u, float v) {
  const int u0 = static_cast<int>(std::floor(u)), v0 = static_cast<int>(std::floor(v));
  const float a = u - static_cast<float>(u0), b = v - static_cast<float>(v0);
  const auto at = [&](int x, int y) {
    x = std::clamp(x, 0, t.cols - 1);
    y = std::clamp(y, 0, t.rows - 1);
    return static_cast<float>(t.at<std::uint8_t>(y, x));
  };
  return (1 - b) * ((1 - a) * at(u0, v0) + a * at(u0 + 1, v0)) + b * ((1 - a) * at(u0, v0 + 1) + a * at(u0 + 1, v0 + 1));
}

}  // namespace

PinholeCamera PinholeCamera::webcam(int width, int height, double horizontal_fov_deg) {
  PinholeCamera c;
  c.width = width;
  c.height = height;
  c.fx = c.fy = 0.5 * width / std::tan(0.5 * horizontal_fov_deg * std::numbers::pi / 180.0);
  c.cx = 0.5 * (width - 1);
  c.cy = 0.5 * (height - 1);
  c.distortion = {-0.08, 0.02, 0.0005, -0.0003, 0.0};  // mild barrel distortion, as cheap webcams show
  return c;
}

Eigen::Vector2d PinholeCamera::project(const Eigen::Vector3d& p) const {
  const double x = p.x() / p.z(), y = p.y() / p.z();
  const double r2 = x * x + y * y;
  const auto& d = distortion;
  const double radial = 1 + d[0] * r2 + d[1] * r2 * r2 + d[4] * r2 * r2 * r2;
  const double xd = x * radial + 2 * d[2] * x * y + d[3] * (r2 + 2 * x * x);
  const double yd = y * radial + d[2] * (r2 + 2 * y * y) + 2 * d[3] * x * y;
  return {fx * xd + cx, fy * yd + cy};
}

io::CameraIntrinsics PinholeCamera::intrinsics() const {
  io::CameraIntrinsics c;
  c.image_width = width;
  c.image_height = height;
  c.K << fx, 0, cx, 0, fy, cy, 0, 0, 1;
  c.distortion.assign(distortion.begin(), distortion.end());
  return c;
}

cv::Mat PinholeCamera::K() const { return (cv::Mat_<double>(3, 3) << fx, 0, cx, 0, fy, cy, 0, 0, 1); }
cv::Mat PinholeCamera::D() const {
  return (cv::Mat_<double>(1, 5) << distortion[0], distortion[1], distortion[2], distortion[3], distortion[4]);
}

Result<PrintedSheet> aruco_marker_sheet(const std::string& dictionary, int marker_id, double size_mm,
                                        const Rigid3& T_world_sheet) {
  const auto id = tracking::opencv_dictionary(dictionary);
  if (!id) return fail(Errc::invalid_argument, fmt::format("unknown ArUco dictionary '{}'", dictionary));
  const auto size = io::dictionary_size(dictionary);
  if (marker_id < 0 || !size || marker_id >= *size) {
    return fail(Errc::invalid_argument, fmt::format("marker id {} is outside {}", marker_id, dictionary));
  }
  if (!(size_mm > 0)) return fail(Errc::invalid_argument, fmt::format("marker size {} mm must be > 0", size_mm));
  const cv::Ptr<cv::aruco::Dictionary> dict = cv::aruco::getPredefinedDictionary(*id);
  const int cells = dict->markerSize + 2;  // data bits plus the black border
  constexpr int kCellPx = 24;
  cv::Mat marker;
  cv::aruco::drawMarker(dict, marker_id, cells * kCellPx, marker, 1);
  PrintedSheet sheet;
  sheet.texture = cv::Mat(cv::Size((cells + 2) * kCellPx, (cells + 2) * kCellPx), CV_8UC1, cv::Scalar(255));
  marker.copyTo(sheet.texture(cv::Rect(kCellPx, kCellPx, cells * kCellPx, cells * kCellPx)));
  sheet.width_mm = sheet.height_mm = size_mm * (cells + 2) / cells;
  sheet.T_world_sheet = T_world_sheet;
  const double h = size_mm / 2;
  sheet.p_sheet_points = {{-h, h, 0}, {h, h, 0}, {h, -h, 0}, {-h, -h, 0}};
  sheet.point_ids = {marker_id * 4, marker_id * 4 + 1, marker_id * 4 + 2, marker_id * 4 + 3};
  return sheet;
}

Result<PrintedSheet> checkerboard_sheet(int inner_cols, int inner_rows, double square_mm, const Rigid3& T_world_sheet) {
  if (inner_cols < 2 || inner_rows < 2 || !(square_mm > 0)) {
    return fail(Errc::invalid_argument, fmt::format("a checkerboard needs at least 2x2 inner corners and squares > 0 mm, "
                                                    "got {}x{} and {} mm",
                                                    inner_cols, inner_rows, square_mm));
  }
  constexpr int kSquarePx = 32;
  const int sx = inner_cols + 3, sy = inner_rows + 3;  // squares plus a one-square white margin
  PrintedSheet sheet;
  sheet.texture = cv::Mat(cv::Size(sx * kSquarePx, sy * kSquarePx), CV_8UC1, cv::Scalar(255));
  for (int r = 1; r < sy - 1; ++r) {
    for (int c = 1; c < sx - 1; ++c) {
      if ((r + c) % 2 == 0) sheet.texture(cv::Rect(c * kSquarePx, r * kSquarePx, kSquarePx, kSquarePx)).setTo(0);
    }
  }
  sheet.width_mm = sx * square_mm;
  sheet.height_mm = sy * square_mm;
  sheet.T_world_sheet = T_world_sheet;
  for (int r = 0; r < inner_rows; ++r) {
    for (int c = 0; c < inner_cols; ++c) {
      sheet.p_sheet_points.emplace_back(-sheet.width_mm / 2 + (2 + c) * square_mm, sheet.height_mm / 2 - (2 + r) * square_mm, 0.0);
      sheet.point_ids.push_back(r * inner_cols + c);
    }
  }
  return sheet;
}

Result<PrintedSheet> circle_grid_sheet(int cols, int rows, double spacing_mm, bool asymmetric, const Rigid3& T_world_sheet, double diameter_fraction) {
  // Asymmetric rows lie `spacing` apart and their circles 2 spacings apart along the row, so the
  // nearest neighbours (the next row's) are sqrt(2) spacings away; symmetric, one.
  const double nearest = asymmetric ? std::sqrt(2.0) : 1.0;
  if (cols < (asymmetric ? 2 : 3) || rows < 3 || !(spacing_mm > 0) || !std::isfinite(spacing_mm) || !(diameter_fraction > 0) ||
      !(diameter_fraction < 0.9 * nearest))
    return fail(Errc::invalid_argument, fmt::format("a grid of circles needs at least {}x3 of them, a positive spacing and circles that do not touch, "
                                                    "got {}x{}, {} mm, diameter {} of the spacing",
                                                    asymmetric ? 2 : 3, cols, rows, spacing_mm, diameter_fraction));
  constexpr int kSpacingPx = 48;
  const int span_x = asymmetric ? 2 * (cols - 1) + 1 : cols - 1, span_y = rows - 1;
  PrintedSheet sheet;
  sheet.texture = cv::Mat(cv::Size((span_x + 2) * kSpacingPx, (span_y + 2) * kSpacingPx), CV_8UC1, cv::Scalar(255));
  sheet.width_mm = (span_x + 2) * spacing_mm;
  sheet.height_mm = (span_y + 2) * spacing_mm;
  sheet.T_world_sheet = T_world_sheet;
  // Drawn at 16x sub-pixel precision with anti-aliased edges (shift 4).
  const double radius_px = 0.5 * diameter_fraction * kSpacingPx;
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) {
      const int i = asymmetric ? 2 * c + r % 2 : c;
      const double x_px = (1 + i) * kSpacingPx - 0.5, y_px = (1 + r) * kSpacingPx - 0.5;  // pixel centres at integers
      cv::circle(sheet.texture, cv::Point(static_cast<int>(std::lround(x_px * 16)), static_cast<int>(std::lround(y_px * 16))),
                 static_cast<int>(std::lround(radius_px * 16)), cv::Scalar(0), cv::FILLED, cv::LINE_AA, 4);
      sheet.p_sheet_points.emplace_back(-sheet.width_mm / 2 + (1 + i) * spacing_mm, sheet.height_mm / 2 - (1 + r) * spacing_mm, 0.0);
      sheet.point_ids.push_back(r * cols + c);
    }
  return sheet;
}

Result<PrintedSheet> charuco_board_sheet(int squares_x, int squares_y, double square_mm, double marker_mm,
                                         const std::string& dictionary, const Rigid3& T_world_sheet) {
  if (squares_x < 2 || squares_y < 2 || !(square_mm > 0) || !(marker_mm > 0) || !(marker_mm < square_mm)) {
    return fail(Errc::invalid_argument, fmt::format("a ChArUco board needs at least 2x2 squares and 0 < marker < square, got {}x{}, "
                                                    "square {} mm, marker {} mm",
                                                    squares_x, squares_y, square_mm, marker_mm));
  }
  const auto id = tracking::opencv_dictionary(dictionary);
  if (!id) return fail(Errc::invalid_argument, fmt::format("unknown ArUco dictionary '{}'", dictionary));
  const auto dict = cv::aruco::getPredefinedDictionary(*id);
  const int markers = (squares_x * squares_y) / 2;
  if (dict->bytesList.rows < markers) {
    return fail(Errc::invalid_argument, fmt::format("a {}x{} ChArUco board needs {} markers; {} has {}", squares_x, squares_y,
                                                    markers, dictionary, dict->bytesList.rows));
  }
  constexpr int kSquarePx = 96;
  const auto board = cv::aruco::CharucoBoard::create(squares_x, squares_y, static_cast<float>(square_mm),
                                                     static_cast<float>(marker_mm), dict);
  cv::Mat drawn;
  board->draw(cv::Size(squares_x * kSquarePx, squares_y * kSquarePx), drawn, 0, 1);
  PrintedSheet sheet;
  cv::copyMakeBorder(drawn, sheet.texture, kSquarePx, kSquarePx, kSquarePx, kSquarePx, cv::BORDER_CONSTANT, cv::Scalar(255));
  sheet.width_mm = (squares_x + 2) * square_mm;
  sheet.height_mm = (squares_y + 2) * square_mm;
  sheet.T_world_sheet = T_world_sheet;
  // OpenCV's board frame: origin at the board's top-left corner, x right, y down in the print.
  for (std::size_t i = 0; i < board->chessboardCorners.size(); ++i) {
    const cv::Point3f& c = board->chessboardCorners[i];
    sheet.p_sheet_points.emplace_back(-sheet.width_mm / 2 + square_mm + c.x, sheet.height_mm / 2 - square_mm - c.y, 0.0);
    sheet.point_ids.push_back(static_cast<int>(i));
  }
  return sheet;
}

Result<PrintedSheet> check_pattern_sheet(const tracking::CheckPattern& p, const Rigid3& T_world_sheet) {
  if (p.id_a == p.id_b) return fail(Errc::invalid_argument, fmt::format("the check pattern needs two different ids, got {} twice", p.id_a));
  if (!(p.marker_mm > 0) || !(p.distance_mm >= 1.5 * p.marker_mm) || !std::isfinite(p.distance_mm)) {
    return fail(Errc::invalid_argument, fmt::format("check pattern: marker {} mm and distance {} mm (at least 1.5 markers) are needed",
                                                    p.marker_mm, p.distance_mm));
  }
  auto a = aruco_marker_sheet(p.dictionary, p.id_a, p.marker_mm, Rigid3::Identity());
  if (!a) return std::unexpected(a.error());
  auto b = aruco_marker_sheet(p.dictionary, p.id_b, p.marker_mm, Rigid3::Identity());
  if (!b) return std::unexpected(b.error());
  // One texture: both marker sheets (each with its quiet zone) pasted on white at their places.
  const double px_per_mm = a->texture.cols / a->width_mm;
  PrintedSheet sheet;
  sheet.width_mm = p.distance_mm + 2 * p.marker_mm + a->width_mm;
  sheet.height_mm = 2 * p.marker_mm + a->height_mm;
  sheet.texture = cv::Mat(cv::Size(static_cast<int>(std::lround(sheet.width_mm * px_per_mm)), static_cast<int>(std::lround(sheet.height_mm * px_per_mm))),
                          CV_8UC1, cv::Scalar(255));
  sheet.width_mm = sheet.texture.cols / px_per_mm;  // exact to the texture's pixels
  sheet.height_mm = sheet.texture.rows / px_per_mm;
  cv::Mat turned;
  cv::rotate(b->texture, turned, cv::ROTATE_90_COUNTERCLOCKWISE);
  const auto paste = [&](const cv::Mat& tile, double centre_x_mm) {
    const int x = static_cast<int>(std::lround((sheet.width_mm / 2 + centre_x_mm) * px_per_mm - tile.cols / 2.0));
    const int y = (sheet.texture.rows - tile.rows) / 2;
    tile.copyTo(sheet.texture(cv::Rect(x, y, tile.cols, tile.rows)));
    // The tile's true centre on the sheet (pixel rounding included), sheet frame mm.
    return Eigen::Vector3d((x + tile.cols / 2.0) / px_per_mm - sheet.width_mm / 2, sheet.height_mm / 2 - (y + tile.rows / 2.0) / px_per_mm, 0);
  };
  const Eigen::Vector3d ca = paste(a->texture, -p.distance_mm / 2);
  const Eigen::Vector3d cb = paste(turned, p.distance_mm / 2);
  const Rigid3 T_sheet_b = [&] {
    Rigid3 T = Rigid3::Identity();
    T.linear() = so3_exp(Eigen::Vector3d(0, 0, std::numbers::pi / 2));
    T.translation() = cb;
    return T;
  }();
  for (std::size_t k = 0; k < a->p_sheet_points.size(); ++k) {
    sheet.p_sheet_points.push_back(ca + a->p_sheet_points[k]);
    sheet.point_ids.push_back(a->point_ids[k]);
  }
  for (std::size_t k = 0; k < b->p_sheet_points.size(); ++k) {
    sheet.p_sheet_points.push_back(T_sheet_b * b->p_sheet_points[k]);
    sheet.point_ids.push_back(b->point_ids[k]);
  }
  sheet.T_world_sheet = T_world_sheet;
  return sheet;
}

Result<CameraRenderer> CameraRenderer::create(const PinholeCamera& camera, const RenderOptions& options) {
  if (camera.width <= 0 || camera.height <= 0 || camera.width > 8192 || camera.height > 8192 || !(camera.fx > 0) ||
      !(camera.fy > 0)) {
    return fail(Errc::invalid_argument, fmt::format("camera {}x{} px with fx {} fy {} is not a camera", camera.width,
                                                    camera.height, camera.fx, camera.fy));
  }
  if (options.supersampling < 1 || options.supersampling > 8) {
    return fail(Errc::invalid_argument, fmt::format("supersampling {} must be 1..8", options.supersampling));
  }
  if (!(options.noise_sigma >= 0) || !(options.defocus_sigma_px >= 0) || !std::isfinite(options.gain)) {
    return fail(Errc::invalid_argument, "noise, defocus and gain must be finite and non-negative");
  }
  return CameraRenderer(camera, options);
}

CameraRenderer::CameraRenderer(const PinholeCamera& camera, const RenderOptions& options)
    : camera_(camera), options_(options) {
  // The undistorted ray of every subsample, computed once: invert the distortion by fixed-point
  // iteration (as OpenCV's undistortPoints does, with more iterations).
  const int s = options.supersampling;
  rays_.resize(static_cast<std::size_t>(camera.width) * camera.height * s * s);
  const auto& d = camera.distortion;
  std::size_t n = 0;
  for (int v = 0; v < camera.height; ++v) {
    for (int u = 0; u < camera.width; ++u) {
      for (int b = 0; b < s; ++b) {
        for (int a = 0; a < s; ++a) {
          const double pu = u + (a + 0.5) / s - 0.5, pv = v + (b + 0.5) / s - 0.5;
          const double xd = (pu - camera.cx) / camera.fx, yd = (pv - camera.cy) / camera.fy;
          double x = xd, y = yd;
          for (int it = 0; it < 50; ++it) {
            const double r2 = x * x + y * y;
            const double radial = 1 + d[0] * r2 + d[1] * r2 * r2 + d[4] * r2 * r2 * r2;
            const double dx = 2 * d[2] * x * y + d[3] * (r2 + 2 * x * x);
            const double dy = d[2] * (r2 + 2 * y * y) + 2 * d[3] * x * y;
            const double nx = (xd - dx) / radial, ny = (yd - dy) / radial;
            const bool converged = std::abs(nx - x) + std::abs(ny - y) < 1e-12;
            x = nx;
            y = ny;
            if (converged) break;
          }
          rays_[n++] = Eigen::Vector3f(static_cast<float>(x), static_cast<float>(y), 1.0f);
        }
      }
    }
  }
  // The wall behind is static and smooth at the pixel scale: shade it once per pixel, with
  // low-frequency value noise on the viewing direction.
  background_pixels_ = cv::Mat(camera.height, camera.width, CV_32FC1);
  for (int v = 0; v < camera.height; ++v) {
    for (int u = 0; u < camera.width; ++u) {
      const Eigen::Vector3f& ray = rays_[(static_cast<std::size_t>(v) * camera.width + u) * s * s + (s * s) / 2];
      background_pixels_.at<float>(v, u) = options.background + 30.0f * value_noise(6 * ray.x() + 3.1f, 6 * ray.y() + 7.7f, options.seed) +
                                           12.0f * value_noise(25 * ray.x(), 25 * ray.y(), options.seed + 1);
    }
  }
}

RenderedImage CameraRenderer::render(const std::vector<PrintedSheet>& sheets, const Rigid3& T_camera_world,
                                     const std::optional<Rigid3>& T_camera_world_end) {
  const int s = options_.supersampling;
  const int samples = s * s;
  const int W = camera_.width, H = camera_.height;
  RenderedImage out;

  // Poses per time bin: subsample k of a pixel is exposed at time (k + 0.5) / samples.
  const Vector6d motion = T_camera_world_end ? se3_log(T_camera_world.inverse() * *T_camera_world_end) : Vector6d::Zero();
  struct SheetPose {
    Eigen::Matrix3f R_sheet_camera;
    Eigen::Vector3f o_sheet;  // camera centre in the sheet frame
  };
  std::vector<std::vector<SheetPose>> poses(static_cast<std::size_t>(samples));
  for (int k = 0; k < samples; ++k) {
    const double t = T_camera_world_end ? (k + 0.5) / samples : 0.5;
    const Rigid3 T_cw = T_camera_world * se3_exp(t * motion);
    for (const PrintedSheet& sheet : sheets) {
      const Rigid3 T_sheet_camera = (T_cw * sheet.T_world_sheet).inverse();
      poses[static_cast<std::size_t>(k)].push_back({T_sheet_camera.linear().cast<float>(), T_sheet_camera.translation().cast<float>()});
    }
  }
  const Rigid3 T_cw_mid = T_camera_world * se3_exp(0.5 * motion);

  // Each sheet can only be hit inside the pixel box of its projected outline (plus blur margin).
  std::vector<cv::Rect> boxes;
  const cv::Rect image_rect(0, 0, W, H);
  for (const PrintedSheet& sheet : sheets) {
    cv::Rect box = image_rect;
    double x0 = 1e9, y0 = 1e9, x1 = -1e9, y1 = -1e9;
    bool in_front = true;
    for (int e = 0; e < 2 && in_front; ++e) {
      const Rigid3 T = (e == 0 ? T_camera_world : T_camera_world * se3_exp(motion)) * sheet.T_world_sheet;
      for (int i = 0; i <= 16; ++i) {  // the outline, densely, so that distortion cannot bend it out of the box
        const double f = i / 16.0;
        for (const Eigen::Vector2d& q : {Eigen::Vector2d(f - 0.5, -0.5), Eigen::Vector2d(f - 0.5, 0.5),
                                         Eigen::Vector2d(-0.5, f - 0.5), Eigen::Vector2d(0.5, f - 0.5)}) {
          const Eigen::Vector3d p = T * Eigen::Vector3d(q.x() * sheet.width_mm, q.y() * sheet.height_mm, 0);
          if (p.z() <= 1e-3) {
            in_front = false;
            break;
          }
          const Eigen::Vector2d px = camera_.project(p);
          x0 = std::min(x0, px.x());
          y0 = std::min(y0, px.y());
          x1 = std::max(x1, px.x());
          y1 = std::max(y1, px.y());
        }
      }
    }
    if (in_front) {
      const double m = 3.0;
      box = cv::Rect(cv::Point(static_cast<int>(std::floor(std::max(-1.0, x0 - m))), static_cast<int>(std::floor(std::max(-1.0, y0 - m)))),
                     cv::Point(static_cast<int>(std::ceil(std::min(W + 1.0, x1 + m))), static_cast<int>(std::ceil(std::min(H + 1.0, y1 + m))))) &
            image_rect;
    }
    boxes.push_back(box);
  }

  cv::Mat radiance = background_pixels_.clone();
  cv::Rect any;  // union of the sheets' boxes: outside it every pixel sees only the wall
  for (const cv::Rect& b : boxes) any |= b;
  std::vector<std::size_t> candidates;
  for (int v = any.y; v < any.y + any.height; ++v) {
    float* row = radiance.ptr<float>(v);
    for (int u = any.x; u < any.x + any.width; ++u) {
      candidates.clear();
      for (std::size_t i = 0; i < sheets.size(); ++i) {
        if (boxes[i].contains(cv::Point(u, v))) candidates.push_back(i);
      }
      if (candidates.empty()) continue;
      float sum = 0.0f;
      const std::size_t base = (static_cast<std::size_t>(v) * W + u) * samples;
      for (int k = 0; k < samples; ++k) {
        const Eigen::Vector3f& ray = rays_[base + static_cast<std::size_t>(k)];
        // Scramble which time bin each subsample gets, so motion blur has no regular pattern.
        const int bin = (k * 7 + u * 3 + v * 5) % samples;
        float value = -1.0f;
        float nearest = std::numeric_limits<float>::max();
        for (const std::size_t i : candidates) {
          const SheetPose& P = poses[static_cast<std::size_t>(bin)][i];
          const Eigen::Vector3f d = P.R_sheet_camera * ray;
          if (std::abs(d.z()) < 1e-9f) continue;
          const float t = -P.o_sheet.z() / d.z();
          if (t <= 0 || t >= nearest) continue;
          const Eigen::Vector3f hit = P.o_sheet + t * d;
          const PrintedSheet& sheet = sheets[i];
          const float tu = (hit.x() / static_cast<float>(sheet.width_mm) + 0.5f) * sheet.texture.cols - 0.5f;
          const float tv = (0.5f - hit.y() / static_cast<float>(sheet.height_mm)) * sheet.texture.rows - 0.5f;
          if (tu < -0.5f || tv < -0.5f || tu > sheet.texture.cols - 0.5f || tv > sheet.texture.rows - 0.5f) continue;
          nearest = t;
          // The back of the paper shows no print.
          value = P.o_sheet.z() > 0 ? bilinear(sheet.texture, tu, tv) : 200.0f;
        }
        if (value < 0) value = background_pixels_.at<float>(v, u);
        sum += value;
      }
      row[u] = sum / static_cast<float>(samples);
    }
  }
  if (options_.defocus_sigma_px > 0) cv::GaussianBlur(radiance, radiance, cv::Size(0, 0), options_.defocus_sigma_px);
  cv::Mat noise(H, W, CV_32FC1);
  cv::RNG rng(static_cast<std::uint64_t>(options_.seed) * 1'000'003ull + frame_++);
  rng.fill(noise, cv::RNG::NORMAL, 0.0, options_.noise_sigma);
  cv::Mat exposed = radiance * options_.gain + options_.offset + noise;
  exposed.convertTo(out.image, CV_8UC1);  // saturates at 0 and 255, as a sensor does

  for (std::size_t i = 0; i < sheets.size(); ++i) {
    const Rigid3 T_camera_sheet = T_cw_mid * sheets[i].T_world_sheet;
    out.T_camera_sheet.push_back(T_camera_sheet);
    for (std::size_t k = 0; k < sheets[i].p_sheet_points.size(); ++k) {
      const Eigen::Vector3d p = T_camera_sheet * sheets[i].p_sheet_points[k];
      RenderedPoint rp{i, sheets[i].point_ids[k], Eigen::Vector2d::Zero(), false};
      if (p.z() > 0) {
        rp.pixel = camera_.project(p);
        rp.visible = rp.pixel.x() >= 0 && rp.pixel.y() >= 0 && rp.pixel.x() <= W - 1 && rp.pixel.y() <= H - 1;
      }
      out.points.push_back(rp);
    }
  }
  return out;
}

Rigid3 sample_board_pose(const PinholeCamera& camera, double board_width_mm, const BoardPoseSpread& spread, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-0.5, 0.5);
  Rigid3 T_camera_board = Rigid3::Identity();
  // Drawn one by one, so that the sequence does not hang on the order a compiler evaluates arguments in.
  const double ax = u(rng), ay = u(rng), az = u(rng);
  T_camera_board.linear() = so3_exp(Eigen::Vector3d(std::numbers::pi + spread.tilt * ax, spread.tilt * ay, 0.3 * az));
  const double z = camera.fx * board_width_mm / (spread.fill * camera.width) * (1.0 + spread.depth * u(rng));
  const double x = u(rng), y = u(rng);
  T_camera_board.translation() = z * Eigen::Vector3d(spread.across * x * camera.width / camera.fx, spread.across * y * camera.height / camera.fy, 1.0);
  return T_camera_board;
}

bool all_points_inside(const RenderedImage& shot, const PinholeCamera& camera, double margin_px) {
  return std::all_of(shot.points.begin(), shot.points.end(), [&](const RenderedPoint& p) {
    return p.visible && p.pixel.x() > margin_px && p.pixel.y() > margin_px && p.pixel.x() < camera.width - 1 - margin_px &&
           p.pixel.y() < camera.height - 1 - margin_px;
  });
}

Result<BoardView> render_board_view(CameraRenderer& renderer, const PinholeCamera& camera, const PrintedSheet& board,
                                    const BoardPoseSpread& spread, std::mt19937& rng, int max_poses) {
  BoardView view;
  PrintedSheet sheet = board;
  // A board taller than wide (acircles:4x11) is sized by its height, as the image's aspect allows.
  const double span_mm = board.height_mm > board.width_mm ? std::max(board.width_mm, board.height_mm * camera.width / camera.height) : board.width_mm;
  while (view.poses_drawn < max_poses) {
    ++view.poses_drawn;
    view.T_camera_board = sample_board_pose(camera, span_mm, spread, rng);
    sheet.T_world_sheet = view.T_camera_board;
    view.shot = renderer.render({sheet}, Rigid3::Identity());
    if (all_points_inside(view.shot, camera)) return view;
  }
  return fail(Errc::invalid_argument, fmt::format("the board ({:g} mm wide) left the {}x{} px image in {} poses in a row: it does not fit "
                                                  "at this size and field of view",
                                                  board.width_mm, camera.width, camera.height, max_poses));
}

}  // namespace ignav::sim
