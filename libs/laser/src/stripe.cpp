// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/laser/stripe.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <Eigen/Eigenvalues>
#include <fmt/format.h>
#include <opencv2/imgproc.hpp>

namespace ignav::laser {

namespace {

/// The image less its background, as float: minus the laser-off image, or each column's median.
cv::Mat foreground(const cv::Mat& grey, const cv::Mat& background) {
  cv::Mat f;
  grey.convertTo(f, CV_32F);
  if (!background.empty()) {
    cv::Mat b;
    background.convertTo(b, CV_32F);
    return f - b;
  }
  std::vector<float> column(static_cast<std::size_t>(f.rows));
  for (int c = 0; c < f.cols; ++c) {
    for (int r = 0; r < f.rows; ++r) column[static_cast<std::size_t>(r)] = f.at<float>(r, c);
    auto mid = column.begin() + static_cast<std::ptrdiff_t>(column.size() / 2);
    std::nth_element(column.begin(), mid, column.end());
    const float median = *mid;
    for (int r = 0; r < f.rows; ++r) f.at<float>(r, c) -= median;
  }
  return f;
}

/// A sampled Gaussian and its first two derivatives, from -k to k, as correlation kernels: the
/// smoothed image's derivative at 0 is sum f(i) d1[i] (d1 is the derivative mirrored: +x g(x)).
struct Kernels {
  int k = 0;
  std::vector<double> g, d1, d2;
  explicit Kernels(double sigma) : k(static_cast<int>(std::ceil(3 * sigma))) {
    double sum = 0;
    for (int i = -k; i <= k; ++i) {
      const double x = i, e = std::exp(-x * x / (2 * sigma * sigma));
      g.push_back(e);
      d1.push_back(x / (sigma * sigma) * e);
      d2.push_back((x * x / (sigma * sigma) - 1) / (sigma * sigma) * e);
      sum += e;
    }
    for (auto* v : {&g, &d1, &d2})
      for (double& x : *v) x /= sum;
  }
};

/// Gaussian derivatives of f at pixel (c, r): gradient (x, y) and Hessian, indices clamped at the border.
struct Local {
  Eigen::Vector2d grad;
  Eigen::Matrix2d hessian;
};
Local derivatives(const cv::Mat& f, int c, int r, const Kernels& k) {
  double gx = 0, gy = 0, gxx = 0, gyy = 0, gxy = 0;
  for (int i = -k.k; i <= k.k; ++i) {
    const float* row = f.ptr<float>(std::clamp(r + i, 0, f.rows - 1));
    const std::size_t yi = static_cast<std::size_t>(i + k.k);
    double s_g = 0, s_d1 = 0, s_d2 = 0;  // along x with g, d1, d2
    for (int j = -k.k; j <= k.k; ++j) {
      const double v = row[std::clamp(c + j, 0, f.cols - 1)];
      const std::size_t xi = static_cast<std::size_t>(j + k.k);
      s_g += v * k.g[xi];
      s_d1 += v * k.d1[xi];
      s_d2 += v * k.d2[xi];
    }
    gx += s_d1 * k.g[yi];
    gy += s_g * k.d1[yi];
    gxx += s_d2 * k.g[yi];
    gyy += s_g * k.d2[yi];
    gxy += s_d1 * k.d1[yi];
  }
  Local out;
  out.grad = Eigen::Vector2d(gx, gy);
  out.hessian << gxx, gxy, gxy, gyy;
  return out;
}

}  // namespace

Result<Stripe> extract_stripe(const cv::Mat& image, const cv::Mat& background, const StripeOptions& o) {
  if (image.empty()) return fail(Errc::invalid_argument, "the stripe image is empty");
  cv::Mat grey;
  if (image.channels() == 3) {
    cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
  } else if (image.channels() == 1) {
    grey = image;
  } else {
    return fail(Errc::invalid_argument, fmt::format("the stripe image has {} channels; expected 1 (grey) or 3 (BGR)", image.channels()));
  }
  if (grey.depth() != CV_8U && grey.depth() != CV_16U)
    return fail(Errc::invalid_argument, "the stripe image must be 8- or 16-bit");
  cv::Mat back;
  if (!background.empty()) {
    if (background.channels() == 3) cv::cvtColor(background, back, cv::COLOR_BGR2GRAY);
    else back = background;
    if (back.size() != grey.size() || back.depth() != grey.depth())
      return fail(Errc::invalid_argument, fmt::format("the background image is {}x{}, the stripe image {}x{} (and both must have one depth)", back.cols,
                                                      back.rows, grey.cols, grey.rows));
  }
  if (!(o.width_px > 0) || !(o.max_width_px > 0) || !(o.min_peak > 0) || !(o.sigma_px >= 0) || !(o.second_peak_ratio > 0) ||
      !std::isfinite(o.width_px + o.max_width_px + o.min_peak + o.sigma_px + o.second_peak_ratio))
    return fail(Errc::invalid_argument, "the stripe's width, largest width, least peak and second-peak ratio must be positive and finite");
  int first = 0, count = grey.cols;
  if (o.columns) {
    std::tie(first, count) = *o.columns;
    if (first < 0 || count < 1 || first + count > grey.cols)
      return fail(Errc::invalid_argument, fmt::format("columns {} to {} are not within the image's 0 to {}", first, first + count - 1, grey.cols - 1));
  }
  const double saturation = o.saturation > 0 ? o.saturation : 0.98 * (grey.depth() == CV_8U ? 255.0 : 65535.0);
  const cv::Mat f = foreground(grey, back);
  const double sigma = o.sigma_px > 0 ? o.sigma_px : std::max(0.8, o.width_px / std::sqrt(3.0));
  const Kernels kernels(sigma);
  const int apart = std::max(3, static_cast<int>(std::ceil(1.5 * o.width_px)));  // a second peak this far off is another ridge

  Stripe out;
  for (int c = first; c < first + count; ++c) {
    ++out.columns_searched;
    int best = 0;
    float peak = -1e30f;
    for (int r = 0; r < f.rows; ++r)
      if (const float v = f.at<float>(r, c); v > peak) peak = v, best = r;
    if (peak < o.min_peak) {
      ++out.weak;
      continue;
    }
    // The ridge's extent: down from the peak to a tenth of it on each side.
    int lo = best, hi = best;
    while (lo > 0 && f.at<float>(lo - 1, c) > 0.1f * peak) --lo;
    while (hi + 1 < f.rows && f.at<float>(hi + 1, c) > 0.1f * peak) ++hi;
    float second = 0;
    for (int r = 0; r < f.rows; ++r)
      if ((r < lo - apart || r > hi + apart) && f.at<float>(r, c) > second) second = f.at<float>(r, c);
    if (second >= o.second_peak_ratio * peak) {
      ++out.double_peaks;
      continue;
    }
    if (!back.empty() && o.max_reflectance_change > 0) {
      // Under the ridge and two columns either side (an edge across the stripe too); changes
      // below 8 % of the type's range are the sensor's noise, not the print.
      const int from = std::max(0, lo - apart), to = std::min(f.rows - 1, hi + apart);
      double least = 1e300, most = 0;
      for (int r = from; r <= to; ++r)
        for (int cc = std::max(0, c - 2); cc <= std::min(f.cols - 1, c + 2); ++cc) {
          const double b = back.depth() == CV_8U ? back.at<unsigned char>(r, cc) : back.at<unsigned short>(r, cc);
          least = std::min(least, b);
          most = std::max(most, b);
        }
      const double range = back.depth() == CV_8U ? 255.0 : 65535.0;
      if (most - least > std::max(o.max_reflectance_change * most, 0.08 * range)) {
        ++out.edges;
        continue;
      }
    }
    double w = 0, m = 0, mm = 0;
    for (int r = lo; r <= hi; ++r) {
      const double v = std::max(0.0f, f.at<float>(r, c));
      w += v;
      m += v * r;
    }
    m /= w;
    for (int r = lo; r <= hi; ++r) mm += std::max(0.0f, f.at<float>(r, c)) * (r - m) * (r - m);
    const double width = 2 * std::sqrt(mm / w);
    if (width > o.max_width_px) {
      ++out.wide;
      continue;
    }
    StripePoint p;
    p.peak = peak;
    p.width_px = width;
    const int raw = grey.depth() == CV_8U ? grey.at<unsigned char>(best, c) : grey.at<unsigned short>(best, c);
    p.saturated = raw >= saturation;
    if (o.method == StripeMethod::centroid) {
      // The grey-level centroid over the ridge down to a tenth of its peak (m above): with only
      // the pixels above half the peak it locks towards pixel centres by up to 0.1 px.
      p.pixel = Eigen::Vector2d(c, m);
      out.points.push_back(p);
      continue;
    }
    // Steger: from the brightest pixel, the ridge's centre along the Hessian's strongest
    // (most negative) direction; where it lies beyond this pixel, step to the next and again.
    int r = best, previous = -1;
    bool found = false;
    for (int step = 0; step < 6; ++step) {
      const Local d = derivatives(f, c, r, kernels);
      const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(d.hessian);
      const Eigen::Vector2d n = eig.eigenvectors().col(0);  // the smaller (most negative) eigenvalue's
      const double curvature = eig.eigenvalues()(0);
      if (!(curvature < 0)) break;
      const Eigen::Vector2d offset = (-n.dot(d.grad) / curvature) * n;
      const int next = r + (offset.y() > 0 ? 1 : -1);
      // Within this pixel, or between it and the one it came from (a centre near the border
      // between two pixels is estimated from either side a little differently).
      if (std::abs(offset.y()) <= 0.5 || (next == previous && std::abs(offset.y()) <= 1.0)) {
        p.pixel = Eigen::Vector2d(c, r) + offset;
        found = std::abs(offset.x()) <= 1.0;  // a steep stripe's centre may lie in the next column
        break;
      }
      previous = r;
      r = next;
      if (r < 0 || r >= f.rows) break;
    }
    if (!found) {
      ++out.wide;  // no ridge centre within a pixel of the peak: not a line's profile
      continue;
    }
    out.points.push_back(p);
  }
  if (out.points.empty())
    return fail(Errc::not_found, fmt::format("no laser stripe in the image: of {} columns, {} without a peak of {} grey levels above the background, "
                                             "{} too wide, {} with a second peak (a reflection), {} on an edge of the surface's print",
                                             out.columns_searched, out.weak, o.min_peak, out.wide, out.double_peaks, out.edges));
  return out;
}

}  // namespace ignav::laser
