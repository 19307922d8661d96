// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/experiments/evaluations.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <random>

#include <fmt/format.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "ignav/core/rigid.hpp"
#include "ignav/io/camera_io.hpp"
#include "ignav/io/mesh_io.hpp"
#include "ignav/io/pose_io.hpp"
#include "ignav/io/sequence_io.hpp"
#include "ignav/io/tool_io.hpp"
#include "ignav/registration/icp.hpp"
#include "ignav/registration/monte_carlo.hpp"
#include "ignav/sim/simulated_camera_source.hpp"
#include "ignav/tasks/options.hpp"
#include "ignav/tracking/camera_tracker.hpp"

namespace ignav::experiments {

using nlohmann::json;

// tracking-rate


namespace {

/// The README's example tools: a 60 mm reference marker and a two-marker pointer.
std::vector<io::ToolDefinition> example_tools() {
  Rigid3 second = Rigid3::Identity();
  second.translation() = Eigen::Vector3d(60, 0, 0);
  return {io::ToolDefinition{"Reference", "DICT_4X4_50", {io::MarkerDefinition{0, 60.0, Rigid3::Identity()}}, std::nullopt},
          io::ToolDefinition{"Stylus", "DICT_4X4_50",
                             {io::MarkerDefinition{1, 35.0, Rigid3::Identity()}, io::MarkerDefinition{2, 35.0, second}},
                             std::nullopt}};
}

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  const double i = q * static_cast<double>(v.size() - 1);
  const auto lo = static_cast<std::size_t>(i);
  const auto hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (i - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

}  // namespace

Result<json> run_tracking_rate(const TrackingRateOptions& c) {
  if (c.frames < 1 || c.frames > 10'000'000) return fail(Errc::invalid_argument, fmt::format("--frames {} must be 1..10000000", c.frames));
  std::vector<io::ToolDefinition> tools;
  if (!c.tools.empty()) {
    auto read = io::read_tool_definitions(c.tools);
    if (!read) return std::unexpected(read.error());
    tools = *read;
  } else if (c.camera == "sim") {
    tools = example_tools();
  } else {
    return fail(Errc::invalid_argument, "--tools is required with a live camera");
  }
  io::CameraIntrinsics intrinsics;
  std::unique_ptr<tracking::CameraSource> source;
  if (c.camera == "sim") {
    const sim::PinholeCamera camera = sim::PinholeCamera::webcam(c.image_size.first, c.image_size.second);
    intrinsics = camera.intrinsics();
    sim::SimulatedSceneOptions scene;
    scene.reference = tools.front().name;
    scene.loop_frames = 120;  // rendered up front: the rate measured is the tracker's, not the renderer's
    auto s = sim::SimulatedCameraSource::create(camera, tools, scene);
    if (!s) return std::unexpected(s.error());
    source = std::move(*s);
  } else {
    if (c.intrinsics.empty()) return fail(Errc::invalid_argument, "--intrinsics is required with a live camera");
    auto read = io::read_camera_intrinsics(c.intrinsics);
    if (!read) return std::unexpected(read.error());
    intrinsics = *read;
    source = tracking::video_source(c.camera, {intrinsics.image_width, intrinsics.image_height, 0});
  }
  tracking::MarkerTrackerOptions options;
  options.reference = tools.front().name;
  if (c.filter) options.filter = tracking::OneEuroOptions{};
  auto marker_tracker = tracking::MarkerTracker::create(tools, intrinsics, options);
  if (!marker_tracker) return std::unexpected(marker_tracker.error());
  tracking::CameraTracker tracker(std::move(source), std::move(*marker_tracker));
  if (auto ok = tracker.connect(); !ok) return std::unexpected(ok.error());
  if (auto ok = tracker.start_tracking(); !ok) return std::unexpected(ok.error());

  // Everything stays in memory until the last frame: no file I/O inside the timed loop.
  std::vector<TrackingFrame> recorded;
  std::vector<double> latency_ms;
  recorded.reserve(static_cast<std::size_t>(c.frames));
  latency_ms.reserve(static_cast<std::size_t>(c.frames));
  std::size_t ok_poses = 0;
  const auto start = Clock::now();
  std::string ended;
  while (static_cast<int>(recorded.size()) < c.frames) {
    auto frame = tracker.next_frame(std::chrono::milliseconds(2000));
    const auto done = Clock::now();
    if (!frame) {
      if (frame.error().code == Errc::timeout) continue;
      ended = frame.error().message;
      break;
    }
    latency_ms.push_back(std::chrono::duration<double, std::milli>(done - frame->stamp).count());
    for (const auto& t : frame->tools) ok_poses += t.status == ToolStatus::ok ? 1 : 0;
    recorded.push_back(std::move(*frame));
    if (c.progress && recorded.size() % 50 == 0) c.progress(static_cast<double>(recorded.size()) / c.frames);
  }
  const double seconds = std::chrono::duration<double>(Clock::now() - start).count();
  tracker.disconnect();
  if (recorded.empty()) return fail(Errc::device, fmt::format("no frame was tracked: {}", ended));
  if (!c.out.empty()) {
    auto writer = io::SequenceWriter::open(c.out);
    if (!writer) return std::unexpected(writer.error());
    for (const auto& f : recorded) {
      const double t = std::chrono::duration<double>(f.stamp - recorded.front().stamp).count();
      if (auto ok = writer->append(io::to_sequence_frame(f, t)); !ok) return std::unexpected(ok.error());
    }
    if (auto ok = writer->close(); !ok) return std::unexpected(ok.error());
  }
  const std::size_t tool_count = recorded.front().tools.size();
  return json{{"camera", c.camera},
              {"frames", recorded.size()},
              {"seconds", seconds},
              {"rate_hz", static_cast<double>(recorded.size()) / seconds},
              {"latency_ms", {{"median", quantile(latency_ms, 0.5)}, {"p95", quantile(latency_ms, 0.95)},
                              {"p99", quantile(latency_ms, 0.99)}, {"max", quantile(latency_ms, 1.0)}}},
              {"ok_fraction", tool_count ? static_cast<double>(ok_poses) / static_cast<double>(recorded.size() * tool_count) : 0.0},
              {"filter", c.filter ? "one-euro" : "none"},
              {"filter_lag_ms_at_100_mm_s", c.filter ? json(1000 * tracking::filter_lag_s(tracking::OneEuroOptions{}, 100)) : json(0)},
              {"ended", ended},
              {"recording", c.out.string()}};
}

// tre-map


Result<json> run_tre_map(const TreMapOptions& c) {
  auto mesh = io::read_mesh(c.model);
  if (!mesh) return std::unexpected(mesh.error());
  if (mesh->points.empty()) return fail(Errc::invalid_argument, fmt::format("{}: the model has no points", c.model.string()));
  auto estimated = io::read_rigid_file(c.estimated, "--estimated");
  if (!estimated) return std::unexpected(estimated.error());
  auto truth = io::read_rigid_file(c.truth, "--true");
  if (!truth) return std::unexpected(truth.error());
  PointScalars tre{"TRE_mm", {}};
  double sq = 0, worst = 0;
  for (const auto& p : mesh->points) {
    const double e = (*estimated * p - *truth * p).norm();
    tre.values.push_back(e);
    sq += e * e;
    worst = std::max(worst, e);
  }
  std::erase_if(mesh->point_scalars, [](const PointScalars& s) { return s.name == "TRE_mm"; });
  mesh->point_scalars.push_back(std::move(tre));
  if (c.out.extension() == ".stl") return fail(Errc::invalid_argument, "-o: STL cannot hold the per-vertex TRE; write .vtk or .ply");
  if (auto ok = io::write_mesh(c.out, *mesh); !ok) return std::unexpected(ok.error());
  return json{{"rms_mm", std::sqrt(sq / static_cast<double>(mesh->points.size()))}, {"max_mm", worst},
              {"vertices", mesh->points.size()}, {"output", c.out.string()}, {"scalar", "TRE_mm"}};
}

// registration-mc


namespace {

/// The candidate pool: `count` vertices of the model spread by farthest-point sampling, or points
/// on an organ-sized ellipsoid (80 x 60 x 40 mm semi-axes) without a model.
Result<std::vector<Eigen::Vector3d>> candidate_pool(const RegistrationMcOptions& c) {
  std::vector<Eigen::Vector3d> source;
  if (!c.model.empty()) {
    auto mesh = io::read_mesh(c.model);
    if (!mesh) return std::unexpected(mesh.error());
    source = std::move(mesh->points);
  } else {
    std::mt19937 rng(c.seed);
    std::normal_distribution<double> g;
    for (int i = 0; i < 4000; ++i) {
      const Eigen::Vector3d u = Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized();
      source.emplace_back(80 * u.x(), 60 * u.y(), 40 * u.z());
    }
  }
  if (source.size() < c.candidates) {
    return fail(Errc::invalid_argument, fmt::format("the model has {} vertices; {} candidates were asked for", source.size(), c.candidates));
  }
  std::vector<Eigen::Vector3d> pool = registration::farthest_point_sample(source, c.candidates);
  return pool;
}

/// TRE (measured and predicted), FRE and the FLE estimate against N, as a PNG.
Result<void> write_mc_plot(const std::filesystem::path& path, const std::vector<registration::MonteCarloRow>& rows, double fle_mm) {
  const int W = 900, H = 600, left = 80, right = 220, top = 40, bottom = 70;
  cv::Mat img(H, W, CV_8UC3, cv::Scalar(255, 255, 255));
  double ymax = fle_mm;
  for (const auto& r : rows) ymax = std::max({ymax, r.tre_p95_mm, r.fre_rms_mm, r.fle_estimate_rms_mm});
  ymax *= 1.1;
  const double nmin = static_cast<double>(rows.front().points), nmax = static_cast<double>(rows.back().points);
  const auto X = [&](double n) { return left + static_cast<int>((n - nmin) / std::max(1.0, nmax - nmin) * (W - left - right)); };
  const auto Y = [&](double v) { return H - bottom - static_cast<int>(v / ymax * (H - top - bottom)); };
  const cv::Scalar axis(60, 60, 60);
  cv::line(img, {left, H - bottom}, {W - right, H - bottom}, axis, 1, cv::LINE_AA);
  cv::line(img, {left, H - bottom}, {left, top}, axis, 1, cv::LINE_AA);
  for (const auto& r : rows) {
    const int x = X(static_cast<double>(r.points));
    cv::line(img, {x, H - bottom}, {x, H - bottom + 5}, axis);
    cv::putText(img, std::to_string(r.points), {x - 8, H - bottom + 22}, cv::FONT_HERSHEY_SIMPLEX, 0.45, axis, 1, cv::LINE_AA);
  }
  for (int k = 0; k <= 5; ++k) {
    const double v = ymax * k / 5;
    cv::line(img, {left - 5, Y(v)}, {left, Y(v)}, axis);
    cv::putText(img, fmt::format("{:.2f}", v), {left - 60, Y(v) + 5}, cv::FONT_HERSHEY_SIMPLEX, 0.45, axis, 1, cv::LINE_AA);
  }
  cv::putText(img, "registration points N", {(W - right) / 2 - 60, H - 25}, cv::FONT_HERSHEY_SIMPLEX, 0.55, axis, 1, cv::LINE_AA);
  cv::putText(img, "mm", {left - 30, top - 15}, cv::FONT_HERSHEY_SIMPLEX, 0.55, axis, 1, cv::LINE_AA);
  struct Series {
    const char* name;
    cv::Scalar colour;
    double (*value)(const registration::MonteCarloRow&);
  };
  const Series series[] = {
      {"TRE (measured RMS)", {200, 60, 30}, [](const registration::MonteCarloRow& r) { return r.tre_rms_mm; }},
      {"TRE (predicted, FWM)", {230, 160, 90}, [](const registration::MonteCarloRow& r) { return r.predicted_tre_rms_mm; }},
      {"TRE p95", {150, 110, 110}, [](const registration::MonteCarloRow& r) { return r.tre_p95_mm; }},
      {"FRE (RMS)", {30, 120, 230}, [](const registration::MonteCarloRow& r) { return r.fre_rms_mm; }},
      {"FLE estimate", {40, 170, 40}, [](const registration::MonteCarloRow& r) { return r.fle_estimate_rms_mm; }},
  };
  int legend_y = top + 10;
  for (const auto& s : series) {
    for (std::size_t k = 0; k + 1 < rows.size(); ++k) {
      cv::line(img, {X(static_cast<double>(rows[k].points)), Y(s.value(rows[k]))}, {X(static_cast<double>(rows[k + 1].points)), Y(s.value(rows[k + 1]))},
               s.colour, 2, cv::LINE_AA);
    }
    cv::line(img, {W - right + 15, legend_y}, {W - right + 45, legend_y}, s.colour, 2, cv::LINE_AA);
    cv::putText(img, s.name, {W - right + 52, legend_y + 5}, cv::FONT_HERSHEY_SIMPLEX, 0.45, axis, 1, cv::LINE_AA);
    legend_y += 24;
  }
  cv::line(img, {left, Y(fle_mm)}, {W - right, Y(fle_mm)}, {40, 170, 40}, 1, cv::LINE_AA);
  cv::putText(img, fmt::format("true FLE {:.2f} mm", fle_mm), {W - right + 15, legend_y + 5}, cv::FONT_HERSHEY_SIMPLEX, 0.45, axis, 1, cv::LINE_AA);
  try {
    if (!cv::imwrite(path.string(), img)) return fail(Errc::io, fmt::format("{}: could not write the plot", path.string()));
  } catch (const cv::Exception& e) {
    return fail(Errc::io, fmt::format("{}: {}", path.string(), e.what()));
  }
  return {};
}

}  // namespace

Result<json> run_registration_mc(const RegistrationMcOptions& c) {
  auto pool = candidate_pool(c);
  if (!pool) return std::unexpected(pool.error());
  registration::MonteCarloOptions o;
  o.min_points = c.min_points;
  o.max_points = c.max_points;
  o.repetitions = c.repetitions;
  o.fle_mm = c.fle_mm;
  o.seed = c.seed;
  o.progress = [&c](double f) {
    if (c.progress) c.progress(f);
    return true;
  };
  const auto start = std::chrono::steady_clock::now();
  auto rows = registration::registration_monte_carlo(*pool, o);
  if (!rows) return std::unexpected(rows.error());
  json table = json::array();
  std::string csv = "points,fre_rms_mm,fle_estimate_rms_mm,tre_rms_mm,tre_p95_mm,predicted_tre_rms_mm,fre_tre_correlation\n";
  for (const auto& r : *rows) {
    table.push_back({{"points", r.points},
                     {"fre_rms_mm", r.fre_rms_mm},
                     {"fle_estimate_rms_mm", r.fle_estimate_rms_mm},
                     {"tre_rms_mm", r.tre_rms_mm},
                     {"tre_p95_mm", r.tre_p95_mm},
                     {"predicted_tre_rms_mm", r.predicted_tre_rms_mm},
                     {"fre_tre_correlation", r.fre_tre_correlation}});
    csv += fmt::format("{},{:.6f},{:.6f},{:.6f},{:.6f},{:.6f},{:.6f}\n", r.points, r.fre_rms_mm, r.fle_estimate_rms_mm, r.tre_rms_mm, r.tre_p95_mm,
                       r.predicted_tre_rms_mm, r.fre_tre_correlation);
  }
  if (!c.plot.empty()) {
    if (auto ok = write_mc_plot(c.plot, *rows, c.fle_mm); !ok) return std::unexpected(ok.error());
  }
  if (!c.csv.empty()) {
    std::ofstream out(c.csv);
    out << csv;
    if (!out) return fail(Errc::io, fmt::format("{}: could not write the table", c.csv.string()));
  }
  return json{{"rows", table},
              {"candidates", pool->size()},
              {"repetitions", c.repetitions},
              {"fle_mm", c.fle_mm},
              {"model", c.model.empty() ? "ellipsoid 80 x 60 x 40 mm" : c.model.string()},
              {"seconds", std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count()},
              {"plot", c.plot.string()},
              {"csv", c.csv.string()}};
}

namespace {

json summary_json(const sim::AccuracySummary& s) {
  return {{"median_mm", s.median_mm}, {"p95_mm", s.p95_mm}, {"max_mm", s.max_mm}, {"locations_measured", s.measured}};
}

}  // namespace

Result<json> run_tracking_accuracy(const TrackingAccuracyOptions& c) {
  sim::AccuracyExperimentOptions options;
  options.frames = c.frames;
  options.seed = c.seed;
  sim::AccuracyFrames frames;
  io::CameraIntrinsics intrinsics;
  std::unique_ptr<tracking::CameraSource> live;
  if (c.camera == "sim") {
    auto size = tasks::parse_size(c.size);
    if (!size) return std::unexpected(size.error());
    const sim::PinholeCamera camera = sim::PinholeCamera::webcam(size->first, size->second);
    intrinsics = camera.intrinsics();
    auto f = sim::simulated_accuracy_frames(camera, options);
    if (!f) return std::unexpected(f.error());
    frames = std::move(*f);
  } else {
    if (c.intrinsics.empty()) return fail(Errc::invalid_argument, "--intrinsics is required with a live camera");
    if (!c.wait_for_placement) return fail(Errc::invalid_argument, "a live camera needs someone to place the plates: no prompt was given");
    auto read = io::read_camera_intrinsics(c.intrinsics);
    if (!read) return std::unexpected(read.error());
    intrinsics = *read;
    live = tracking::video_source(c.camera, {intrinsics.image_width, intrinsics.image_height, 0});
    if (auto ok = live->open(); !ok) return std::unexpected(ok.error());
    frames = [&live, &c, options](const sim::AccuracyLocation& where) -> Result<std::vector<cv::Mat>> {
      if (auto placed = c.wait_for_placement(where); !placed) return std::unexpected(placed.error());
      std::vector<cv::Mat> images;
      for (int i = 0; i < options.frames; ++i) {
        auto shot = live->grab(std::chrono::milliseconds(2000));
        if (!shot) return std::unexpected(shot.error());
        images.push_back(shot->value.clone());
      }
      return images;
    };
  }
  auto result = sim::run_accuracy_experiment(intrinsics, options, frames, c.progress);
  if (!result) return std::unexpected(result.error());
  json rows = json::array();
  for (const auto& r : result->rows) {
    rows.push_back({{"location", r.location.name()},
                    {"row", fmt::format("r{}", r.location.row + 1)},
                    {"column", std::string(1, static_cast<char>('a' + r.location.column))},
                    {"height_mm", r.location.height_mm},
                    {"tre_paper_mm", std::isfinite(r.tre_paper_mm) ? json(r.tre_paper_mm) : json(nullptr)},
                    {"tre_ignav_mm", std::isfinite(r.tre_ignav_mm) ? json(r.tre_ignav_mm) : json(nullptr)},
                    {"ignav_frames", r.ignav_frames},
                    {"note", r.note}});
  }
  const double ratio = result->paper.median_mm / result->ignav.median_mm;
  const bool met = result->ignav.measured == 27 && result->ignav.median_mm < 2.0 && ratio >= 5.0;
  return json{{"camera", c.camera},
              {"frames_per_location", c.frames},
              {"targets", options.targets},
              {"paper", summary_json(result->paper)},
              {"ignav", summary_json(result->ignav)},
              {"ratio_median", ratio},
              {"target", "ignav median < 2 mm and >= 5x lower than the paper's method"},
              {"target_met", met},
              {"locations", rows}};
}

}  // namespace ignav::experiments
