// SPDX-License-Identifier: BSD-3-Clause
// The teaching paper's webcam accuracy experiment, reproducible by anyone: two printed objects
// with a known relative transform (100 mm apart) are placed at 27 locations (a 3x3 grid over the
// view at three heights above the table), and the target registration error of their estimated
// relative transform is measured over 20 points in [0,100]^3 mm.
//
// Two methods see the same images at every location:
//  - "paper": each object is one 50 mm marker, posed alone (cv::aruco::estimatePoseSingleMarkers)
//    from one frame, without corner refinement, as the paper did;
//  - "ignav": each object is a plate of two 50 mm markers (the paper's marker and one beside it),
//    solved as one multi-marker tool from sub-pixel corners, with the planar ambiguity resolved,
//    and the relative pose averaged over the frames taken while the objects stand still.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "ignav/core/frames.hpp"
#include "ignav/core/result.hpp"
#include "ignav/io/camera_io.hpp"
#include "ignav/io/tool_io.hpp"
#include "ignav/sim/simulated_camera.hpp"

namespace ignav::sim {

struct AccuracyExperimentOptions {
  double marker_mm = 50.0;       ///< black square of each marker
  double separation_mm = 100.0;  ///< between the two objects' centres, along their x axis
  double plate_pitch_mm = 70.0;  ///< ignav's plate: its two markers' centres this far apart (along y)
  std::array<double, 3> heights_mm{5.0, 115.0, 260.0};
  int frames = 30;   ///< per location; the paper's method uses the first
  int targets = 20;  ///< TRE points in [0,100]^3 mm
  std::string dictionary = "DICT_4X4_50";
  std::uint32_t seed = 1;
};

/// One of the 27 placements. Rows r1..r3 run top to bottom of the image, columns a..c left to right.
struct AccuracyLocation {
  int row = 0;     ///< 0..2
  int column = 0;  ///< 0..2
  int height = 0;  ///< index into heights_mm
  double height_mm = 0.0;
  [[nodiscard]] std::string name() const;  ///< "r2b@115"
};

struct AccuracyRow {
  AccuracyLocation location;
  double tre_paper_mm = 0.0;  ///< NaN when the paper's method could not see both markers
  double tre_ignav_mm = 0.0;  ///< NaN when ignav never tracked both plates
  int ignav_frames = 0;       ///< frames whose relative pose entered ignav's average
  std::string note;           ///< why a method has no result
};

struct AccuracySummary {
  double median_mm = 0.0;
  double p95_mm = 0.0;
  double max_mm = 0.0;
  int measured = 0;  ///< locations with a result (the statistics are over these)
};

struct AccuracyResult {
  std::vector<AccuracyRow> rows;  ///< 27, row-major over (row, column, height)
  AccuracySummary paper;
  AccuracySummary ignav;
  std::vector<Eigen::Vector3d> targets_mm;  ///< the TRE points, in the second object's frame
};

/// The two objects as ignav tools: "PlateA" (ids 0, 1) and "PlateB" (ids 2, 3). Marker 0 and 2 at
/// y = +pitch/2 are the paper's markers; each plate's frame is centred between its markers.
[[nodiscard]] std::vector<io::ToolDefinition> accuracy_plates(const AccuracyExperimentOptions& options);

/// The images of one location: `frames` of them, taken while the objects stand still.
using AccuracyFrames = std::function<Result<std::vector<cv::Mat>>(const AccuracyLocation&)>;

/// Runs every location through both methods. `camera` must be the camera that took the images.
/// invalid_argument for bad options; errors of `frames` are passed on.
[[nodiscard]] Result<AccuracyResult> run_accuracy_experiment(const io::CameraIntrinsics& camera,
                                                             const AccuracyExperimentOptions& options,
                                                             const AccuracyFrames& frames,
                                                             const std::function<void(double)>& progress = {});

/// The simulated setup: a webcam 650 mm above the table, tilted 15 degrees, the two plates lying flat
/// on a stand at each location, the pair centred on the grid point of the view (image fractions
/// 0.2/0.5/0.8, pulled in where the pair would leave the image). Each location gets its own
/// exposure (gain 0.85..1.15) and every frame its own sensor noise.
struct SimulatedAccuracySetup {
  double camera_height_mm = 650.0;
  double camera_tilt_deg = 15.0;
  RenderOptions render{.supersampling = 3, .defocus_sigma_px = 0.8, .noise_sigma = 2.0};
};
[[nodiscard]] Result<AccuracyFrames> simulated_accuracy_frames(const PinholeCamera& camera,
                                                               const AccuracyExperimentOptions& options,
                                                               const SimulatedAccuracySetup& setup = {});

}  // namespace ignav::sim
