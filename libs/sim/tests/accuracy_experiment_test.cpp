// SPDX-License-Identifier: BSD-3-Clause
// The teaching paper's accuracy experiment in simulation: ignav's target is a median TRE below 2 mm
// over the 27 locations and at least five times lower than the paper's method in the same run. The
// bounds below are tighter than the target, sized from seeds 1-10 (10 frames per location): ignav's
// median 0.26-0.59 mm, p95 1.0-3.1 mm; the paper's median 4.5-7.7 mm, 10.6-18.9 times ignav's.
#include "ignav/sim/accuracy_experiment.hpp"

#include <cmath>

#include <gtest/gtest.h>

namespace ignav::sim {
namespace {

TEST(AccuracyExperiment, MeetsTheTargetInSimulation) {
  const auto camera = PinholeCamera::webcam(640, 480);
  AccuracyExperimentOptions options;
  options.frames = 10;  // the command's default is 30; ten keep the test short and still meet the target
  auto frames = simulated_accuracy_frames(camera, options);
  ASSERT_TRUE(frames) << frames.error().message;
  auto result = run_accuracy_experiment(camera.intrinsics(), options, *frames);
  ASSERT_TRUE(result) << result.error().message;
  ASSERT_EQ(result->rows.size(), 27u);
  for (const auto& r : result->rows) {
    std::printf("%-10s paper %8.2f  ignav %6.2f (%d frames) %s\n", r.location.name().c_str(), r.tre_paper_mm, r.tre_ignav_mm,
                r.ignav_frames, r.note.c_str());
  }
  std::printf("paper median %.2f p95 %.2f (%d)  ignav median %.2f p95 %.2f (%d)\n", result->paper.median_mm, result->paper.p95_mm,
              result->paper.measured, result->ignav.median_mm, result->ignav.p95_mm, result->ignav.measured);
  EXPECT_EQ(result->ignav.measured, 27);
  EXPECT_LT(result->ignav.median_mm, 0.8);
  EXPECT_LT(result->ignav.p95_mm, 4.5);
  EXPECT_GE(result->paper.median_mm, 8.0 * result->ignav.median_mm);
}

}  // namespace
}  // namespace ignav::sim
