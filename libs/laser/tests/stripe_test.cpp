// SPDX-License-Identifier: BSD-3-Clause
// The stripe's centres against a drawn stripe of known centre line: a curved, tilted Gaussian
// ridge with speckle on a sloped background with sensor noise; reflections refused, saturation
// flagged, a laser-off image removing a structured background; bad input named.
#include "ignav/laser/stripe.hpp"

#include <cmath>
#include <random>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

namespace ignav::laser {
namespace {

double centre_line(double x) { return 200 + 0.05 * x + 20 * std::sin(x / 100); }

struct Drawn {
  cv::Mat image, background;
};

/// A stripe of profile sd `sd` px and amplitude `peak` along centre_line (at each pixel, the
/// Gaussian of the distance to the line, measured vertically: the line's slope is small), speckle
/// (the laser's intensity times 1 + speckle N(0, 1)), a background sloping from 20 to 60 with a
/// bright blob, sensor noise `noise`. Values clipped to 0..255.
Drawn draw(std::uint32_t seed, double sd = 1.5, double peak = 120, double noise = 2, double speckle = 0.1, bool reflection = false) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> n01(0, 1);
  Drawn d;
  d.image = cv::Mat(480, 640, CV_8UC1);
  d.background = cv::Mat(480, 640, CV_8UC1);
  for (int r = 0; r < 480; ++r)
    for (int c = 0; c < 640; ++c) {
      const double back = 20 + 40.0 * c / 640 + 80 * std::exp(-((c - 500) * (c - 500) + (r - 350) * (r - 350)) / 800.0);
      const double dy = r - centre_line(c);
      double laser = peak * std::exp(-dy * dy / (2 * sd * sd));
      if (reflection && c >= 300 && c < 350) laser += 0.8 * peak * std::exp(-(dy - 60) * (dy - 60) / (2 * sd * sd));
      laser *= std::max(0.0, 1 + speckle * n01(rng));
      d.image.at<unsigned char>(r, c) = cv::saturate_cast<unsigned char>(back + laser + noise * n01(rng));
      d.background.at<unsigned char>(r, c) = cv::saturate_cast<unsigned char>(back + noise * n01(rng));
    }
  return d;
}

double rms_error(const Stripe& s) {
  double ss = 0;
  for (const auto& p : s.points) ss += std::pow(p.pixel.y() - centre_line(p.pixel.x()), 2);
  return std::sqrt(ss / static_cast<double>(s.points.size()));
}

TEST(Stripe, CentresLieOnTheDrawnLineBothWays) {
  // Over seeds 1-5 (speckle 10 %, noise 2 grey levels, a 3 px wide stripe of 120) the RMS errors
  // were at most 0.039 px (Steger) and 0.077 px (centroid), with or without the laser-off image.
  for (std::uint32_t seed = 1; seed <= 5; ++seed) {
    const Drawn d = draw(seed);
    for (const StripeMethod method : {StripeMethod::steger, StripeMethod::centroid}) {
      StripeOptions o;
      o.method = method;
      o.width_px = 3;
      for (const bool with_background : {true, false}) {
        const auto s = extract_stripe(d.image, with_background ? d.background : cv::Mat(), o);
        ASSERT_TRUE(s) << s.error().message;
        const std::string what = "seed " + std::to_string(seed) + (method == StripeMethod::steger ? " steger" : " centroid") +
                                 (with_background ? " off-image" : " median") + ": weak " + std::to_string(s->weak) + ", wide " +
                                 std::to_string(s->wide) + ", double " + std::to_string(s->double_peaks);
        if (with_background) {
          EXPECT_EQ(s->points.size(), 640u) << what;
        } else {
          // Without the laser-off image the background's bright blob stands out of its columns'
          // medians like a reflection, and those columns are refused.
          EXPECT_GT(s->double_peaks, 20) << what;
          EXPECT_EQ(s->points.size() + static_cast<std::size_t>(s->double_peaks), 640u) << what;
        }
        EXPECT_LT(rms_error(*s), method == StripeMethod::steger ? 0.06 : 0.11) << what;
        for (const auto& p : s->points) {
          EXPECT_NEAR(p.width_px, 3.0, 0.8);
          EXPECT_FALSE(p.saturated);
        }
      }
    }
  }
}

TEST(Stripe, AReflectionsColumnsAreRefusedAndSaturationFlagged) {
  const Drawn d = draw(2, 1.5, 150, 2, 0.1, true);
  StripeOptions o;
  o.width_px = 3;
  const auto s = extract_stripe(d.image, d.background, o);
  ASSERT_TRUE(s) << s.error().message;
  EXPECT_EQ(s->double_peaks, 50);
  EXPECT_EQ(s->points.size(), 590u);
  for (const auto& p : s->points) EXPECT_TRUE(p.pixel.x() < 299.5 || p.pixel.x() > 349.5) << p.pixel.x();

  const Drawn bright = draw(3, 1.5, 400, 2, 0.0);
  const auto sat = extract_stripe(bright.image, bright.background, o);
  ASSERT_TRUE(sat) << sat.error().message;
  std::size_t flagged = 0;
  for (const auto& p : sat->points) flagged += p.saturated ? 1 : 0;
  EXPECT_GT(flagged, 600u);
  EXPECT_LT(rms_error(*sat), 0.15) << "a clipped top is still symmetric";
}

TEST(Stripe, APrintsEdgeUnderTheStripeIsRefusedWithTheLaserOffImage) {
  // A dark disc printed on the surface where the stripe crosses it, columns 200-239: the laser's
  // light there is dimmed as the print is, in both images.
  Drawn d = draw(5);
  for (int r = 0; r < 480; ++r)
    for (int c = 200; c < 240; ++c)
      if (std::hypot(c - 220.0, r - (centre_line(220) + 8)) < 12) {
        d.image.at<unsigned char>(r, c) = static_cast<unsigned char>(d.image.at<unsigned char>(r, c) / 5);
        d.background.at<unsigned char>(r, c) = static_cast<unsigned char>(d.background.at<unsigned char>(r, c) / 5);
      }
  StripeOptions o;
  o.width_px = 3;
  const auto s = extract_stripe(d.image, d.background, o);
  ASSERT_TRUE(s) << s.error().message;
  EXPECT_GT(s->edges, 15);
  for (const auto& p : s->points) EXPECT_LT(std::abs(p.pixel.y() - centre_line(p.pixel.x())), 0.3) << "column " << p.pixel.x();
  o.max_reflectance_change = 0;  // no check: the disc's edge pulls the centres off
  const auto unchecked = extract_stripe(d.image, d.background, o);
  ASSERT_TRUE(unchecked);
  EXPECT_EQ(unchecked->edges, 0);
  double worst = 0;
  for (const auto& p : unchecked->points) worst = std::max(worst, std::abs(p.pixel.y() - centre_line(p.pixel.x())));
  EXPECT_GT(worst, 0.3) << "the disc's edge should pull some centres off (else the check proves nothing)";
}

TEST(Stripe, NoStripeAndBadInputAreNamed) {
  const Drawn d = draw(4);
  const auto none = extract_stripe(d.background, d.background);
  ASSERT_FALSE(none);
  EXPECT_EQ(none.error().code, Errc::not_found);
  EXPECT_NE(none.error().message.find("640 without a peak"), std::string::npos) << none.error().message;
  // A wide blur is refused as too wide, not placed.
  StripeOptions narrow;
  narrow.max_width_px = 2;
  const auto wide = extract_stripe(draw(4, 4.0).image, d.background, narrow);
  ASSERT_FALSE(wide);
  EXPECT_NE(wide.error().message.find("640 too wide"), std::string::npos) << wide.error().message;
  EXPECT_EQ(extract_stripe(cv::Mat()).error().code, Errc::invalid_argument);
  EXPECT_EQ(extract_stripe(cv::Mat(10, 10, CV_8UC2)).error().code, Errc::invalid_argument);
  EXPECT_EQ(extract_stripe(cv::Mat(10, 10, CV_32FC1)).error().code, Errc::invalid_argument);
  EXPECT_EQ(extract_stripe(d.image, cv::Mat(10, 10, CV_8UC1)).error().code, Errc::invalid_argument);
  StripeOptions out_of_range;
  out_of_range.columns = std::pair{600, 100};
  const auto range = extract_stripe(d.image, {}, out_of_range);
  ASSERT_FALSE(range);
  EXPECT_NE(range.error().message.find("0 to 639"), std::string::npos);
  StripeOptions some;
  some.columns = std::pair{100, 50};
  some.width_px = 3;
  const auto part = extract_stripe(d.image, d.background, some);
  ASSERT_TRUE(part);
  EXPECT_EQ(part->columns_searched, 50);
}

}  // namespace
}  // namespace ignav::laser
