// SPDX-License-Identifier: BSD-3-Clause
// ignav eval: the seed's evaluation protocols, runnable by anyone.
//   tracking-accuracy  the teaching paper's 27-location TRE experiment (paper's method vs ignav's)
//   tracking-rate      N transforms of a moving tool, timestamped in memory, written at the end
//   tre-map            per-vertex TRE of a registration, as a heat map
//   registration-mc    the touch-based study's cross-validation of paired-point registration
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <limits>
#include <random>
#include <fstream>
#include <string>

#include <fmt/format.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "cli.hpp"
#include "ignav/core/rigid.hpp"
#include "ignav/io/camera_io.hpp"
#include "ignav/io/mesh_io.hpp"
#include "ignav/io/pose_io.hpp"
#include "ignav/io/sequence_io.hpp"
#include "ignav/io/tool_io.hpp"
#include "ignav/io/transform_io.hpp"
#include "ignav/registration/icp.hpp"
#include "ignav/registration/monte_carlo.hpp"
#include "ignav/sim/accuracy_experiment.hpp"
#include "ignav/sim/simulated_camera_source.hpp"
#include "ignav/tracking/camera_tracker.hpp"

namespace ignav::cli {
namespace {

using nlohmann::json;

json summary_json(const sim::AccuracySummary& s) {
  return {{"median_mm", s.median_mm}, {"p95_mm", s.p95_mm}, {"max_mm", s.max_mm}, {"locations_measured", s.measured}};
}

// ------------------------------------------------------------------------------------------------
// eval tracking-accuracy
// ------------------------------------------------------------------------------------------------

struct AccuracyCommand {
  std::string camera = "sim";
  std::filesystem::path intrinsics;
  std::string size = "640x480";
  int frames = 30;
  std::uint32_t seed = 1;
  Common common;
};

Result<json> run_accuracy(const AccuracyCommand& c) {
  sim::AccuracyExperimentOptions options;
  options.frames = c.frames;
  options.seed = c.seed;
  sim::AccuracyFrames frames;
  io::CameraIntrinsics intrinsics;
  std::unique_ptr<tracking::CameraSource> live;
  if (c.camera == "sim") {
    auto size = parse_size(c.size);
    if (!size) return std::unexpected(size.error());
    const sim::PinholeCamera camera = sim::PinholeCamera::webcam(size->first, size->second);
    intrinsics = camera.intrinsics();
    auto f = sim::simulated_accuracy_frames(camera, options);
    if (!f) return std::unexpected(f.error());
    frames = std::move(*f);
  } else {
    if (c.intrinsics.empty()) return fail(Errc::invalid_argument, "--intrinsics is required with a live camera");
    auto read = io::read_camera_intrinsics(c.intrinsics);
    if (!read) return std::unexpected(read.error());
    intrinsics = *read;
    live = tracking::video_source(c.camera, {intrinsics.image_width, intrinsics.image_height, 0});
    if (auto ok = live->open(); !ok) return std::unexpected(ok.error());
    // Live: the user places the two plates at each location and presses Enter.
    frames = [&live, options](const sim::AccuracyLocation& where) -> Result<std::vector<cv::Mat>> {
      fmt::print(stderr, "Place the plates at {} (row {}, column {}, {:g} mm above the table), hold still, press Enter: ",
                 where.name(), where.row + 1, static_cast<char>('a' + where.column), where.height_mm);
      std::string line;
      if (!std::getline(std::cin, line)) return fail(Errc::device, "stdin closed before every location was measured");
      std::vector<cv::Mat> images;
      for (int i = 0; i < options.frames; ++i) {
        auto shot = live->grab(std::chrono::milliseconds(2000));
        if (!shot) return std::unexpected(shot.error());
        images.push_back(shot->value.clone());
      }
      return images;
    };
  }
  ProgressBar bar("27 locations", c.common);
  auto result = sim::run_accuracy_experiment(intrinsics, options, frames, [&](double f) { bar.update(f); });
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

void print_accuracy(const json& r) {
  const auto cell = [](const json& v) { return v.is_null() ? std::string("   --") : fmt::format("{:5.2f}", v.get<double>()); };
  fmt::print("TRE (mm) over {} points in [0,100]^3 mm: paper's method | ignav ({} frames per location, camera {})\n\n",
             r["targets"].get<int>(), r["frames_per_location"].get<int>(), r["camera"].get<std::string>());
  fmt::print("{:10}{:^18}{:^18}{:^18}\n", "", "a", "b", "c");
  const auto& rows = r["locations"];
  for (int row = 0; row < 3; ++row) {
    for (int h = 0; h < 3; ++h) {
      std::string line = h == 0 ? fmt::format("r{} ", row + 1) : "   ";
      line += fmt::format("{:>4g} mm ", rows[static_cast<std::size_t>(row * 9 + h)]["height_mm"].get<double>());
      for (int col = 0; col < 3; ++col) {
        const auto& x = rows[static_cast<std::size_t>(row * 9 + col * 3 + h)];
        line += fmt::format("  {} | {}    ", cell(x["tre_paper_mm"]), cell(x["tre_ignav_mm"]));
      }
      fmt::print("{}\n", line);
    }
  }
  const auto stats = [](const json& s) {
    return fmt::format("median {:.2f} mm, p95 {:.2f} mm, max {:.2f} mm ({} of 27 locations)", s["median_mm"].get<double>(),
                       s["p95_mm"].get<double>(), s["max_mm"].get<double>(), s["locations_measured"].get<int>());
  };
  fmt::print("\npaper's method (one marker each, one frame, no refinement): {}\n", stats(r["paper"]));
  fmt::print("ignav (two-marker plates, edge-refined corners, {} frames averaged): {}\n", r["frames_per_location"].get<int>(),
             stats(r["ignav"]));
  fmt::print("ignav's median is {:.1f}x lower; target (median < 2 mm, >= 5x lower): {}\n", r["ratio_median"].get<double>(),
             r["target_met"].get<bool>() ? "met" : "NOT met");
  for (const auto& x : rows) {
    if (!x["note"].get<std::string>().empty()) fmt::print("  {}: {}\n", x["location"].get<std::string>(), x["note"].get<std::string>());
  }
}

// ------------------------------------------------------------------------------------------------
// eval tracking-rate
// ------------------------------------------------------------------------------------------------

struct RateCommand {
  std::string camera = "sim";
  std::filesystem::path intrinsics;
  std::filesystem::path tools;
  std::string size = "640x480";
  int frames = 1000;
  bool filter = false;
  std::filesystem::path out;
  Common common;
};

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

Result<json> run_rate(const RateCommand& c) {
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
    auto size = parse_size(c.size);
    if (!size) return std::unexpected(size.error());
    const sim::PinholeCamera camera = sim::PinholeCamera::webcam(size->first, size->second);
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
  ProgressBar bar("tracking", c.common);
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
    if (recorded.size() % 50 == 0) bar.update(static_cast<double>(recorded.size()) / c.frames);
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

// ------------------------------------------------------------------------------------------------
// eval tre-map
// ------------------------------------------------------------------------------------------------

struct TreMapCommand {
  std::filesystem::path model;
  std::filesystem::path estimated;
  std::filesystem::path truth;
  std::filesystem::path out;
  Common common;
};

Result<json> run_tre_map(const TreMapCommand& c) {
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

// ------------------------------------------------------------------------------------------------
// eval registration-mc
// ------------------------------------------------------------------------------------------------

struct McCommand {
  std::filesystem::path model;
  std::size_t candidates = 40;
  std::size_t min_points = 5, max_points = 20, repetitions = 1000;
  double fle_mm = 0.5;
  std::uint32_t seed = 1;
  std::filesystem::path plot;
  std::filesystem::path csv;
  Common common;
};

/// The candidate pool: `count` vertices of the model spread by farthest-point sampling, or points
/// on an organ-sized ellipsoid (80 x 60 x 40 mm semi-axes) without a model.
Result<std::vector<Eigen::Vector3d>> candidate_pool(const McCommand& c) {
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

Result<json> run_mc(const McCommand& c) {
  auto pool = candidate_pool(c);
  if (!pool) return std::unexpected(pool.error());
  registration::MonteCarloOptions o;
  o.min_points = c.min_points;
  o.max_points = c.max_points;
  o.repetitions = c.repetitions;
  o.fle_mm = c.fle_mm;
  o.seed = c.seed;
  const bool show = !c.common.json && !c.common.quiet && isatty(fileno(stderr));
  o.progress = [show](double f) {
    if (show) {
      const int filled = static_cast<int>(f * 40);
      std::fprintf(stderr, "\r[%s%s] %3.0f %%", std::string(static_cast<std::size_t>(filled), '#').c_str(),
                   std::string(static_cast<std::size_t>(40 - filled), ' ').c_str(), 100 * f);
    }
    return true;
  };
  const auto start = std::chrono::steady_clock::now();
  auto rows = registration::registration_monte_carlo(*pool, o);
  if (show) std::fprintf(stderr, "\n");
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

}  // namespace

void add_eval_command(CLI::App& app, int& exit_code) {
  auto* eval = app.add_subcommand("eval", "evaluation protocols: tracking accuracy (the teaching paper's Table I), rate, TRE maps, registration Monte Carlo");
  eval->require_subcommand(1);

  auto* accuracy = eval->add_subcommand("tracking-accuracy", "TRE of two markers 100 mm apart at 27 locations, paper's method vs ignav");
  auto a = std::make_shared<AccuracyCommand>();
  accuracy->add_option("--camera", a->camera, "sim | INDEX | DEVICE (live: you place the plates at each prompt)")->capture_default_str();
  accuracy->add_option("--intrinsics", a->intrinsics, "camera.yml (live camera)");
  accuracy->add_option("--size", a->size, "sim: WIDTHxHEIGHT")->capture_default_str();
  accuracy->add_option("--frames", a->frames, "frames per location (ignav averages them; the paper's method uses the first)")->check(finite_range(1, 1e7))
      ->capture_default_str();
  accuracy->add_option("--seed", a->seed, "noise and target seed")->capture_default_str();
  add_common(*accuracy, a->common);
  accuracy->footer(
      "The objects: plate A carries markers 0 (y = +35 mm) and 1 (y = -35 mm), plate B markers 2 and 3,\n"
      "DICT_4X4_50, 50 mm squares; the plates' centres 100 mm apart along x. The paper's method uses\n"
      "markers 0 and 2 alone. Print them with: ignav print marker --id N --size-mm 50 -o mN.png\n"
      "Example:\n  ignav eval tracking-accuracy            # simulation, seeded\n"
      "  ignav eval tracking-accuracy --camera 0 --intrinsics camera.yml");
  accuracy->callback([a, &exit_code] { conclude("eval tracking-accuracy", run_accuracy(*a), a->common, exit_code, print_accuracy); });

  auto* tre_map = eval->add_subcommand("tre-map", "per-vertex TRE of an estimated registration against the true one, as a heat map");
  auto m = std::make_shared<TreMapCommand>();
  tre_map->add_option("--model", m->model, "model mesh (STL, PLY, VTK, OBJ)")->required();
  tre_map->add_option("--estimated", m->estimated, "estimated T (4x4 text), mapping model points the same way as --true")->required();
  tre_map->add_option("--true", m->truth, "true T (4x4 text)")->required();
  tre_map->add_option("-o,--output", m->out, "the mesh with a TRE_mm point scalar (.vtk or .ply)")->required();
  add_common(*tre_map, m->common);
  tre_map->callback([m, &exit_code] {
    conclude("eval tre-map", run_tre_map(*m), m->common, exit_code, [&](const json& r) {
      fmt::print("TRE over {} vertices: RMS {:.3f} mm, max {:.3f} mm; wrote {} (scalar TRE_mm)\n", r["vertices"].get<std::size_t>(),
                 r["rms_mm"].get<double>(), r["max_mm"].get<double>(), r["output"].get<std::string>());
    });
  });

  auto* mc = eval->add_subcommand("registration-mc", "paired-point registration's errors against the number of points, by Monte Carlo");
  auto q = std::make_shared<McCommand>();
  mc->add_option("--model", q->model, "candidate points from this mesh's vertices (default: an organ-sized ellipsoid)");
  mc->add_option("--candidates", q->candidates, "candidate points, spread over the model")->check(finite_range(3, 1e6))->capture_default_str();
  mc->add_option("--min-points", q->min_points, "fewest registration points")->check(finite_range(3, 1e6))->capture_default_str();
  mc->add_option("--max-points", q->max_points, "most registration points")->check(finite_range(3, 1e6))->capture_default_str();
  mc->add_option("--repetitions", q->repetitions, "per N")->check(finite_range(1, 1e7))->capture_default_str();
  mc->add_option("--fle-mm", q->fle_mm, "RMS fiducial localisation error")->check(finite_range(0, 100))->capture_default_str();
  mc->add_option("--seed", q->seed, "")->capture_default_str();
  mc->add_option("--plot", q->plot, "write the errors against N as a PNG");
  mc->add_option("-o,--output", q->csv, "write the table as CSV");
  add_common(*mc, q->common);
  mc->footer("Each repetition draws N of the candidates as fiducials, localises them with noise, registers, and measures TRE at\n"
             "the candidates left out (cross-validation). Example:\n  ignav eval registration-mc --fle-mm 0.5 --plot mc.png -o mc.csv");
  mc->callback([q, &exit_code] {
    conclude("eval registration-mc", run_mc(*q), q->common, exit_code, [&](const json& x) {
      fmt::print("{} candidates, {} repetitions per N, FLE {:.2f} mm ({:.1f} s)\n", x["candidates"].get<std::size_t>(),
                 x["repetitions"].get<std::size_t>(), x["fle_mm"].get<double>(), x["seconds"].get<double>());
      fmt::print("   N    FRE   FLE est   TRE rms   TRE p95   TRE pred   corr(FRE,TRE)\n");
      for (const auto& row : x["rows"]) {
        fmt::print("  {:2}  {:5.3f}    {:5.3f}     {:5.3f}     {:5.3f}      {:5.3f}        {:+.2f}\n", row["points"].get<std::size_t>(),
                   row["fre_rms_mm"].get<double>(), row["fle_estimate_rms_mm"].get<double>(), row["tre_rms_mm"].get<double>(),
                   row["tre_p95_mm"].get<double>(), row["predicted_tre_rms_mm"].get<double>(), row["fre_tre_correlation"].get<double>());
      }
      fmt::print("FRE and TRE are uncorrelated: a small FRE does not mean a small TRE.\n");
      if (!x["plot"].get<std::string>().empty()) fmt::print("wrote {}\n", x["plot"].get<std::string>());
      if (!x["csv"].get<std::string>().empty()) fmt::print("wrote {}\n", x["csv"].get<std::string>());
    });
  });

  auto* rate = eval->add_subcommand("tracking-rate", "rate and latency of N tracked transforms of a moving tool");
  auto r = std::make_shared<RateCommand>();
  rate->add_option("--camera", r->camera, "sim | INDEX | DEVICE | VIDEO")->capture_default_str();
  rate->add_option("--intrinsics", r->intrinsics, "camera.yml (live camera)");
  rate->add_option("--tools", r->tools, "tool definitions (sim: the README's Reference and Stylus)");
  rate->add_option("--size", r->size, "sim: WIDTHxHEIGHT")->capture_default_str();
  rate->add_option("--frames", r->frames, "transforms to acquire")->check(finite_range(1, 1e7))->capture_default_str();
  rate->add_flag("--filter", r->filter, "with the one-euro filter");
  rate->add_option("-o,--output", r->out, "write the transforms at the end (PLUS .igs.mha)");
  add_common(*rate, r->common);
  rate->footer("Example:\n  ignav eval tracking-rate --frames 1000 -o rate.igs.mha");
  rate->callback([r, &exit_code] {
    conclude("eval tracking-rate", run_rate(*r), r->common, exit_code, [&](const json& x) {
      fmt::print("{} frames in {:.2f} s: {:.1f} Hz; latency median {:.2f} ms, p95 {:.2f} ms, max {:.2f} ms; tools ok in {:.1f} % of frames{}\n",
                 x["frames"].get<std::size_t>(), x["seconds"].get<double>(), x["rate_hz"].get<double>(),
                 x["latency_ms"]["median"].get<double>(), x["latency_ms"]["p95"].get<double>(),
                 x["latency_ms"]["max"].get<double>(), 100 * x["ok_fraction"].get<double>(),
                 x["ended"].get<std::string>().empty() ? "" : "; " + x["ended"].get<std::string>());
      if (r->filter) fmt::print("one-euro filter on: it adds {:.0f} ms of lag at 100 mm/s\n", x["filter_lag_ms_at_100_mm_s"].get<double>());
      if (!r->out.empty()) fmt::print("wrote {}\n", r->out.string());
    });
  });
}

}  // namespace ignav::cli
