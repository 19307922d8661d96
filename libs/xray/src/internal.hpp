// SPDX-License-Identifier: BSD-3-Clause
// What the xray module's sources share: a region of interest's check, and the coarse-to-fine pose
// search of the registrations: six parameters (a rotation vector in
// degrees about a centre in the object's frame, a translation in mm) relative to a start; per
// level a CMA-ES run, the first (the global stage) wider and restarted, each later one narrower,
// starting where the last ended.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string_view>
#include <functional>
#include <vector>

#include <Eigen/Core>

#include "ignav/core/carm.hpp"
#include "ignav/core/frames.hpp"
#include "ignav/core/result.hpp"
#include "ignav/xray/metrics.hpp"
#include "ignav/xray/registration.hpp"

namespace ignav::xray::detail {

/// start * (the rotation p[0..2] degrees about centre, then the translation p[3..5] mm).
[[nodiscard]] Rigid3 pose_about(const Rigid3& start, const Eigen::Vector3d& centre, const Eigen::VectorXd& p);

struct LevelSearch {
  std::size_t levels = 1;
  double search_mm = 10, search_deg = 5, narrowing = 4;
  int evaluations_per_level = 600;
  int global_restarts = 1;
  int global_population = 16;
  std::uint32_t seed = 1;
  std::function<bool()> stop;  ///< asked before each CMA-ES run; true: cancelled
};

/// The options' search settings (the patient's and the component's options name them alike).
template <class Options>
[[nodiscard]] LevelSearch level_search(const Options& o) {
  LevelSearch s;
  s.levels = o.levels.size();
  s.search_mm = o.search_mm;
  s.search_deg = o.search_deg;
  s.narrowing = o.narrowing;
  s.evaluations_per_level = o.evaluations_per_level;
  s.global_restarts = o.global_restarts;
  s.seed = o.seed;
  s.stop = o.stop;
  return s;
}

/// The region (first column, first row, columns, rows) to render: the whole image without one;
/// invalid_argument, naming the view, for a region not inside it.
[[nodiscard]] Result<std::array<int, 4>> region_of(const CarmView& view, const std::optional<std::array<int, 4>>& roi);

/// A view and its radiograph fit for registering to: check_view's checks, the image the geometry's
/// size, every value finite (invalid_argument naming the view and the first bad pixel).
[[nodiscard]] Result<void> check_image(const CarmView& view, const Radiograph& image, std::string_view what = "image");

/// The metric's similarity of a model to a radiograph, within the mask.
[[nodiscard]] Result<double> score(const Radiograph& model, const Radiograph& image, Metric metric, const Mask& mask = {});

struct SearchOutcome {
  Eigen::VectorXd best = Eigen::VectorXd::Zero(6);
  double f = 0;
  int evaluations = 0;
};

/// What after_run sees: after each CMA-ES run (the global stage's restarts each count), the level,
/// the run and how many the level has, the evaluations so far, and the level's best f and
/// parameters so far.
struct RunDone {
  std::size_t level = 0;
  int run = 0, runs = 1;
  int evaluations = 0;
  double f = 0;
  Eigen::VectorXd best;
};

/// The public progress of a run done: the level's factor, the similarity (-f) and the pose.
[[nodiscard]] SearchProgress progress_of(const RunDone& d, const std::vector<int>& levels, const Rigid3& start, const Eigen::Vector3d& centre);

/// objective(level, params) to minimise (non-finite: that candidate loses); after_run when set.
[[nodiscard]] Result<SearchOutcome> coarse_to_fine(const std::function<double(std::size_t, const Eigen::VectorXd&)>& objective, const LevelSearch& s,
                                                   const std::function<void(const RunDone&)>& after_run = {},
                                                   const std::function<void(std::size_t, const Eigen::VectorXd&, const Eigen::VectorXd&)>& before_level = {});

}  // namespace ignav::xray::detail
