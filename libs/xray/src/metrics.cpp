// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/xray/metrics.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

namespace ignav::xray {

namespace {

Result<void> same_size(const Radiograph& a, const Radiograph& b, const Mask& mask) {
  if (a.columns != b.columns || a.rows != b.rows)
    return fail(Errc::invalid_argument, fmt::format("the images differ in size: {}x{} and {}x{}", a.columns, a.rows, b.columns, b.rows));
  if (a.values.size() != static_cast<std::size_t>(a.columns) * static_cast<std::size_t>(a.rows) || b.values.size() != a.values.size())
    return fail(Errc::invalid_argument, "an image holds fewer or more values than its size says");
  if (!mask.empty() && mask.size() != a.values.size())
    return fail(Errc::invalid_argument, fmt::format("the mask has {} pixels; the images {}", mask.size(), a.values.size()));
  return {};
}

Result<double> correlation(const std::vector<float>& a, const std::vector<float>& b, const Mask& mask) {
  double sa = 0, sb = 0, n = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (!mask.empty() && !mask[i]) continue;
    sa += a[i];
    sb += b[i];
    n += 1;
  }
  if (n < 2) return fail(Errc::ill_conditioned, "fewer than 2 pixels to compare");
  const double ma = sa / n, mb = sb / n;
  double ab = 0, aa = 0, bb = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (!mask.empty() && !mask[i]) continue;
    const double da = a[i] - ma, db = b[i] - mb;
    ab += da * db;
    aa += da * da;
    bb += db * db;
  }
  if (aa <= 0 || bb <= 0) return fail(Errc::ill_conditioned, "an image has no variance over the pixels compared");
  return ab / std::sqrt(aa * bb);
}

double p95(std::vector<float> v) {
  if (v.empty()) return 0;
  const auto k = static_cast<std::ptrdiff_t>(0.95 * static_cast<double>(v.size() - 1));
  std::nth_element(v.begin(), v.begin() + k, v.end());
  return v[static_cast<std::size_t>(k)];
}

}  // namespace

Gradients sobel(const Radiograph& im) {
  Gradients g{{im.columns, im.rows, std::vector<float>(im.values.size(), 0.0f)}, {im.columns, im.rows, std::vector<float>(im.values.size(), 0.0f)}};
  const int w = im.columns, h = im.rows;
  const auto at = [&](int c, int r) { return im.at(std::clamp(c, 0, w - 1), std::clamp(r, 0, h - 1)); };
  for (int r = 0; r < h; ++r)
    for (int c = 0; c < w; ++c) {
      const std::size_t i = static_cast<std::size_t>(r) * static_cast<std::size_t>(w) + static_cast<std::size_t>(c);
      g.dx.values[i] = (at(c + 1, r - 1) + 2 * at(c + 1, r) + at(c + 1, r + 1) - at(c - 1, r - 1) - 2 * at(c - 1, r) - at(c - 1, r + 1)) / 8.0f;
      g.dy.values[i] = (at(c - 1, r + 1) + 2 * at(c, r + 1) + at(c + 1, r + 1) - at(c - 1, r - 1) - 2 * at(c, r - 1) - at(c + 1, r - 1)) / 8.0f;
    }
  return g;
}

Result<double> ncc(const Radiograph& a, const Radiograph& b, const Mask& mask) {
  if (auto ok = same_size(a, b, mask); !ok) return std::unexpected(ok.error());
  return correlation(a.values, b.values, mask);
}

Result<double> gradient_correlation(const Radiograph& a, const Radiograph& b, const Mask& mask) {
  if (auto ok = same_size(a, b, mask); !ok) return std::unexpected(ok.error());
  const auto ga = sobel(a), gb = sobel(b);
  auto x = correlation(ga.dx.values, gb.dx.values, mask);
  if (!x) return x;
  auto y = correlation(ga.dy.values, gb.dy.values, mask);
  if (!y) return y;
  return 0.5 * (*x + *y);
}

Result<double> gradient_orientation(const Radiograph& a, const Radiograph& b, const Mask& mask, const GradientOrientationOptions& o) {
  if (auto ok = same_size(a, b, mask); !ok) return std::unexpected(ok.error());
  if (!(o.strength > 0) || !std::isfinite(o.strength))
    return fail(Errc::invalid_argument, fmt::format("the strength threshold must be positive, not {}", o.strength));
  const auto ga = sobel(a), gb = sobel(b);
  std::vector<float> ma(a.values.size()), mb(a.values.size());
  for (std::size_t i = 0; i < ma.size(); ++i) {
    ma[i] = std::hypot(ga.dx.values[i], ga.dy.values[i]);
    mb[i] = std::hypot(gb.dx.values[i], gb.dy.values[i]);
  }
  const auto masked = [&](const std::vector<float>& m) {
    if (mask.empty()) return m;
    std::vector<float> out;
    for (std::size_t i = 0; i < m.size(); ++i)
      if (mask[i]) out.push_back(m[i]);
    return out;
  };
  const double ta = o.strength * p95(masked(ma)), tb = o.strength * p95(masked(mb));
  if (!(ta > 0) || !(tb > 0)) return fail(Errc::ill_conditioned, "an image has no gradient over the pixels compared");
  double sum = 0, count = 0;
  for (std::size_t i = 0; i < ma.size(); ++i) {
    if (!mask.empty() && !mask[i]) continue;
    const bool sa = ma[i] > ta, sb = mb[i] > tb;
    if (!sa && !sb) continue;
    count += 1;
    if (!(sa && sb)) continue;
    const double cos_d = (ga.dx.values[i] * gb.dx.values[i] + ga.dy.values[i] * gb.dy.values[i]) / (static_cast<double>(ma[i]) * mb[i]);
    sum += cos_d * cos_d;  // (1 + cos 2 d) / 2 = cos^2 d
  }
  if (count == 0) return fail(Errc::ill_conditioned, "no strong gradient in either image");
  return sum / count;
}

}  // namespace ignav::xray
