// SPDX-License-Identifier: BSD-3-Clause
// A laser line's stripe in a camera image, found per column to sub-pixel accuracy: the stripe
// runs across the image (the light plane roughly perpendicular to the image's columns) and each
// column is searched for its one bright ridge.
//   steger:   the ridge's centre along its normal, from Gaussian derivatives of the image (Steger,
//             "An unbiased detector of curvilinear structures", 1998): at the brightest pixel of the
//             smoothed column, the Hessian's eigenvector across the ridge n and the offset
//             t = -(n . grad) / (n' H n) along it, kept where it lies within the pixel. A curved
//             stripe is followed along its own normal, not the column.
//   centroid: the grey-level centroid of the column's pixels above half the peak, around the peak,
//             after the background is removed.
// The background is a second image with the laser off where there is one, else each column's
// median. Each point carries its quality: the peak above the background, the ridge's width (the
// profile's second moment), and whether the peak is saturated. Columns are refused (and counted)
// where the peak is too weak, the ridge too wide, or a second peak of comparable height stands
// apart from the first (a reflection or a double stripe: which is the laser cannot be told), or,
// with a laser-off image, where the surface's print changes under the ridge.
#pragma once

#include <optional>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "ignav/core/result.hpp"

namespace ignav::laser {

enum class StripeMethod { steger, centroid };

struct StripeOptions {
  StripeMethod method = StripeMethod::steger;
  double sigma_px = 0;            ///< Steger's smoothing; 0: width_px / sqrt(3), the smallest that keeps one ridge
  double width_px = 4;            ///< the stripe's expected width (its profile's standard deviation times 2)
  double min_peak = 20;           ///< the least peak above the background, grey levels
  double max_width_px = 25;       ///< ridges wider than this (second moment times 2) are refused
  double second_peak_ratio = 0.5; ///< a second peak this high, relative to the first, and apart from it refuses the column
  /// With a laser-off image: a column whose laser-off values under the ridge (its extent and a
  /// width beyond, two columns either side) vary by more than this share of their largest (and
  /// more than 8 % of the type's range, the noise's margin) is refused, because a print's
  /// edge (a board's circle) crosses the stripe there and pulls its centre towards the lighter
  /// side (by up to 3 mm on the simulated board). 0: no check.
  double max_reflectance_change = 0.2;
  /// A peak pixel at or above this (the image's own units) is saturated: the point is kept,
  /// flagged. 0: 98 % of the type's range (250 for 8-bit images, 64,224 for 16-bit).
  double saturation = 0;
  /// Only these columns: first column and count (the rest are not searched); none: all.
  std::optional<std::pair<int, int>> columns;
};

struct StripePoint {
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();  ///< OpenCV convention: pixel centres at integers
  double peak = 0;                                  ///< above the background, grey levels
  double width_px = 0;                              ///< twice the profile's standard deviation about the centre
  bool saturated = false;
};

struct Stripe {
  std::vector<StripePoint> points;  ///< at most one per column, in column order
  int columns_searched = 0;
  int weak = 0;    ///< columns without a peak of min_peak
  int wide = 0;    ///< columns whose ridge is wider than max_width_px
  int double_peaks = 0;  ///< columns with a second peak (reflections)
  int edges = 0;         ///< columns where the surface's print changes under the ridge (laser-off image given)
};

/// invalid_argument for an empty image, one that is not 8- or 16-bit single channel (or BGR, turned
/// grey), a background of another size or type, bad options, a column range outside the image;
/// not_found, with the counts, when no column holds the stripe.
[[nodiscard]] Result<Stripe> extract_stripe(const cv::Mat& image, const cv::Mat& background = {}, const StripeOptions& options = {});

}  // namespace ignav::laser
