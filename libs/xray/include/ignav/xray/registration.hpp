// SPDX-License-Identifier: BSD-3-Clause
// 3D-2D registration of a CT to radiographs: the pose T_carm_ct that makes the CT's DRRs most like
// the radiographs, over all views at once. The pose is searched as a rotation about the CT's centre
// and a translation, relative to the start: a global stage (CMA-ES, spread over the search range)
// on the coarsest level of a pyramid, then narrower CMA-ES stages on finer levels, each starting
// where the last one ended. The similarity is one of xray/metrics.hpp, averaged over the views
// (the global stage's may differ from the rest's).
#pragma once

#include <functional>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "ignav/core/carm.hpp"
#include "ignav/core/frames.hpp"
#include "ignav/core/result.hpp"
#include "ignav/xray/drr.hpp"

namespace ignav::xray {

enum class Metric { gradient_orientation, gradient_correlation, ncc };
[[nodiscard]] std::string_view to_string(Metric m) noexcept;

struct XrayView {
  CarmView view;
  Radiograph image;  ///< line integrals, view.size_px in size
};

/// Where a registration's search stands, after each CMA-ES run (each of the global stage's
/// restarts counts): the pyramid level (its factor, its index of how many), the run of the level's
/// runs, the evaluations so far, and the level's best similarity and pose so far.
struct SearchProgress {
  int factor = 1;
  int level = 0, levels = 1;
  int run = 0, runs = 1;
  int evaluations = 0;
  double similarity = 0;
  Rigid3 pose = Rigid3::Identity();
  [[nodiscard]] bool level_done() const noexcept { return run + 1 == runs; }
};

struct Registration3d2dOptions {
  Metric metric = Metric::gradient_orientation;         ///< the finer stages' (and the result's)
  /// The global stage's: GC by default, whose weighting by the gradients' strength makes its
  /// landscape smoother far from the optimum than GO's (on the synthetic spine, GO alone found the
  /// pose from 8 mm / 4 degrees in 4 of 8 starts, GC then GO in every one).
  Metric global_metric = Metric::gradient_correlation;
  /// The pyramid's factors, coarse to fine; the first is the global stage. Empty: by the views'
  /// size, {f, f / 2} with f the largest power of two that leaves the views' shorter side 64
  /// pixels or more (128: 2, 1; 512: 8, 4), so the global stage works on about 64^2 and the finer
  /// on about 128^2. A global stage on 32^2 (the default before) found two vertebrae 15 to 23
  /// degrees off in 5 of 6 noise draws at 128^2, and three vertebrae 1.9 degrees off at 512^2;
  /// on 64^2 with the narrowing below, every one within 0.3 degrees.
  std::vector<int> levels;
  double search_mm = 20.0;        ///< the global stage's spread, per axis
  double search_deg = 10.0;
  double narrowing = 2.0;         ///< each finer stage's spread is this much smaller (4 left the finer stage no room to leave a basin 2 degrees off)
  int evaluations_per_level = 900;  ///< per CMA-ES run
  int global_restarts = 3;          ///< the global stage runs this many times from other seeds; the best is kept
  std::uint32_t seed = 1;
  /// The point (CT patient mm) the rotations turn about; none: the CT's centre. A long CT (a whole
  /// spine) seen at one level turns best about the point the views look at, not its far centre.
  std::optional<Eigen::Vector3d> rotation_centre_lps_mm;
  /// Coarse levels render through a coarser CT (coarser(mu, 2^m)), its voxels' longest side no
  /// larger than half the level's pixels at the CT; the result's similarity is always at full
  /// resolution.
  bool ct_pyramid = true;
  std::function<void(const SearchProgress&)> progress;
  /// Asked before each CMA-ES run; true stops the search with Errc::cancelled.
  std::function<bool()> stop;
};

struct Registration3d2dResult {
  Rigid3 T_carm_ct = Rigid3::Identity();
  double similarity = 0.0;                ///< the mean over the views, at the finest level
  std::vector<double> similarity_per_view;
  int evaluations = 0;                    ///< DRRs of all views together
  double seconds = 0.0;
};

/// invalid_argument for no views, an image whose size is not its view's, a view check_view refuses,
/// levels that are not positive, search ranges that are not; ill_conditioned when a view misses the
/// CT at the start.
[[nodiscard]] Result<Registration3d2dResult> register_3d2d(const AttenuationVolume& mu, std::span<const XrayView> views, const Rigid3& T_start,
                                                           const Registration3d2dOptions& options = {});

/// The pyramid register_3d2d uses when its options name none (see Registration3d2dOptions::levels).
[[nodiscard]] std::vector<int> default_levels(std::span<const XrayView> views);

/// The similarity of each view's DRR at T_carm_ct to its radiograph.
[[nodiscard]] Result<std::vector<double>> similarity(const AttenuationVolume& mu, std::span<const XrayView> views, const Rigid3& T_carm_ct,
                                                     Metric metric);

/// A radiograph averaged in blocks of factor x factor (the image's size divided, rounded down):
/// the image that downsampled(view, factor) sees.
[[nodiscard]] Radiograph downsample_image(const Radiograph& image, int factor);

}  // namespace ignav::xray
