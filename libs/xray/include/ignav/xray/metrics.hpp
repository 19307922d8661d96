// SPDX-License-Identifier: BSD-3-Clause
// Similarity between a radiograph and a DRR, each a pure function of the two images (and an
// optional mask of the pixels to compare, non-zero = used), larger is more alike:
//   NCC  normalised cross-correlation of the values, in [-1, 1];
//   GC   gradient correlation (Penney et al. 1998): the mean of the NCCs of the horizontal and the
//        vertical Sobel gradients, in [-1, 1];
//   GO   gradient orientation: over the pixels where either image's gradient is strong, the mean of
//        (1 + cos 2 dtheta) / 2, dtheta the angle between the two gradients, counted only where
//        both are strong (a pixel strong in one image alone counts 0); in [0, 1]. The double
//        angle makes it blind to the gradient's sign (bone bright or dark), and the strength
//        thresholds (a fraction of each image's 95th-percentile gradient magnitude) keep noise out.
// Errors: invalid_argument for images of different sizes or a mask of another size;
// ill_conditioned where the compared pixels have no variance (NCC, GC) or no strong gradient (GO).
#pragma once

#include <span>
#include <vector>

#include "ignav/core/carm.hpp"
#include "ignav/core/result.hpp"

namespace ignav::xray {

using Mask = std::vector<unsigned char>;  ///< one per pixel, row by row; empty: every pixel

[[nodiscard]] Result<double> ncc(const Radiograph& a, const Radiograph& b, const Mask& mask = {});
[[nodiscard]] Result<double> gradient_correlation(const Radiograph& a, const Radiograph& b, const Mask& mask = {});

struct GradientOrientationOptions {
  double strength = 0.1;  ///< a gradient is strong above this fraction of its image's 95th-percentile magnitude
};
[[nodiscard]] Result<double> gradient_orientation(const Radiograph& a, const Radiograph& b, const Mask& mask = {},
                                                  const GradientOrientationOptions& options = {});

/// The 3x3 Sobel gradients (d/dcolumn, d/drow) of an image; the border pixels copy their neighbour's.
struct Gradients {
  Radiograph dx, dy;
};
[[nodiscard]] Gradients sobel(const Radiograph& image);

}  // namespace ignav::xray
