// SPDX-License-Identifier: BSD-3-Clause
// The evaluation protocols behind `ignav eval`, each a report (JSON) that the app prints:
//   tracking-accuracy the teaching paper's 27-location TRE experiment (paper's method vs ignav's)
//   tracking-rate    N transforms of a moving tool, timestamped in memory, written at the end
//   tre-map          per-vertex TRE of a registration, as a heat map on the model
//   registration-mc  the touch-based study's cross-validation of paired-point registration
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <utility>

#include <nlohmann/json.hpp>

#include "ignav/core/result.hpp"
#include "ignav/sim/accuracy_experiment.hpp"

namespace ignav::experiments {

/// The simulated webcam ("sim", at `size`) or a live camera (a device, with its intrinsics): two
/// plates of markers 100 mm apart at 27 locations, `frames` per location.
struct TrackingAccuracyOptions {
  std::string camera = "sim";
  std::filesystem::path intrinsics;
  std::string size = "640x480";
  int frames = 30;
  std::uint32_t seed = 1;
  /// Live: called before each location's frames, returning once the plates are in place.
  std::function<Result<void>(const sim::AccuracyLocation&)> wait_for_placement;
  std::function<void(double)> progress;  ///< the fraction of locations done
};

/// A simulated webcam (the README's tools unless --tools) or a live camera.
struct TrackingRateOptions {
  std::string camera = "sim";
  std::filesystem::path intrinsics;
  std::filesystem::path tools;
  std::pair<int, int> image_size{640, 480};  ///< sim: the simulated webcam's
  int frames = 1000;
  bool filter = false;
  std::filesystem::path out;
  std::function<void(double)> progress;  ///< the fraction of frames tracked, now and then
};

struct TreMapOptions {
  std::filesystem::path model;
  std::filesystem::path estimated;
  std::filesystem::path truth;
  std::filesystem::path out;
};

struct RegistrationMcOptions {
  std::filesystem::path model;
  std::size_t candidates = 40;
  std::size_t min_points = 5, max_points = 20, repetitions = 1000;
  double fle_mm = 0.5;
  std::uint32_t seed = 1;
  std::filesystem::path plot;
  std::filesystem::path csv;
  std::function<void(double)> progress;  ///< the fraction done
};

/// Per location the TRE of both methods; their median, p95 and max; the ratio of the medians and
/// whether the target (ignav's median < 2 mm and >= 5x lower) is met.
[[nodiscard]] Result<nlohmann::json> run_tracking_accuracy(const TrackingAccuracyOptions& options);
/// Rate, latency (median, p95, p99, max), the fraction of tool poses found, and the recording.
[[nodiscard]] Result<nlohmann::json> run_tracking_rate(const TrackingRateOptions& options);
/// The model with a TRE_mm point scalar (estimated against true transform), written to out (.vtk
/// or .ply: STL cannot hold it); its RMS and maximum.
[[nodiscard]] Result<nlohmann::json> run_tre_map(const TreMapOptions& options);
/// FRE, the FLE estimate, TRE (measured, p95, predicted) and corr(FRE, TRE) per N, with the plot
/// (PNG) and the table (CSV) where asked.
[[nodiscard]] Result<nlohmann::json> run_registration_mc(const RegistrationMcOptions& options);

}  // namespace ignav::experiments
