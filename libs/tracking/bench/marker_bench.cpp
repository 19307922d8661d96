// SPDX-License-Identifier: BSD-3-Clause
// Per-frame cost of ignav's marker tracking (detection, corner refinement, pose, tool solve) against
// OpenCV's bare cv::aruco::detectMarkers with default parameters, on the same rendered frames: two
// four-marker tools in view and moving, one thread. Counters: markers found per frame and their
// corner RMS error against the rendered truth, so that speed is never bought with detections.
#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <numbers>

#include <benchmark/benchmark.h>
#include <opencv2/aruco.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgcodecs.hpp>

#include "ignav/core/rigid.hpp"
#include "ignav/sim/simulated_camera.hpp"
#include "ignav/tracking/camera_tracker.hpp"
#include "ignav/tracking/marker_tracker.hpp"

namespace {

using namespace ignav;

io::ToolDefinition cube(std::string name, int first_id) {
  io::ToolDefinition tool{std::move(name), "DICT_4X4_50", {}, std::nullopt};
  for (int face = 0; face < 4; ++face) {
    Rigid3 T = Rigid3::Identity();
    T.linear() = so3_exp(Eigen::Vector3d(0, 0, face * std::numbers::pi / 2)) * so3_exp(Eigen::Vector3d(0, std::numbers::pi / 2, 0));
    T.translation() = T.linear() * Eigen::Vector3d(0, 0, 25.0);
    tool.markers.push_back(io::MarkerDefinition{first_id + face, 35.0, T});
  }
  return tool;
}

/// A short sequence of frames in which both tools move (periodic, so cycling through it is smooth
/// motion), with the true corners of every marker.
struct Scene {
  sim::PinholeCamera camera;
  std::vector<io::ToolDefinition> tools;
  std::vector<cv::Mat> images;
  std::vector<std::map<int, std::array<Eigen::Vector2d, 4>>> truth;  ///< per frame: marker id -> corners
};

constexpr int kFrames = 30;

const Scene& scene(int width, int height) {
  static std::map<std::pair<int, int>, Scene> cache;
  auto [it, inserted] = cache.try_emplace({width, height});
  Scene& s = it->second;
  if (!inserted) return s;
  s.camera = sim::PinholeCamera::webcam(width, height);
  s.tools = {cube("A", 0), cube("B", 10)};
  auto renderer = sim::CameraRenderer::create(s.camera);
  for (int f = 0; f < kFrames; ++f) {
    const double phase = 2 * std::numbers::pi * f / kFrames;
    std::vector<sim::PrintedSheet> sheets;
    for (int t = 0; t < 2; ++t) {
      Rigid3 T = Rigid3::Identity();
      T.linear() = so3_exp(Eigen::Vector3d(-std::numbers::pi / 2 + 0.4, 0, 0)) *
                   so3_exp(Eigen::Vector3d(0, 0, 0.5 + t + 0.3 * std::sin(phase)));
      // About 8 mm (12 px) per frame at the fastest: a hand's speed at 30 Hz.
      T.translation() = Eigen::Vector3d((t == 0 ? -70 : 70) + 40 * std::sin(phase), 20 * std::cos(phase), 380);
      for (const auto& m : s.tools[static_cast<std::size_t>(t)].markers) {
        sheets.push_back(*sim::aruco_marker_sheet("DICT_4X4_50", m.id, m.size_mm, T * m.T_tool_marker));
      }
    }
    const auto shot = renderer->render(sheets, Rigid3::Identity());
    s.images.push_back(shot.image);
    std::map<int, std::array<Eigen::Vector2d, 4>> corners;
    for (const auto& p : shot.points) corners[p.id / 4][static_cast<std::size_t>(p.id % 4)] = p.pixel;
    s.truth.push_back(std::move(corners));
  }
  return s;
}

/// Markers found per frame (averaged per distinct frame, so that a partial last cycle does not
/// weigh) and their RMS corner error (px) against the truth.
struct Accuracy {
  std::array<double, kFrames> found{};
  std::array<double, kFrames> visits{};
  double sum_sq = 0;
  double corners = 0;
  void add(std::size_t frame, const std::map<int, std::array<Eigen::Vector2d, 4>>& truth, int id,
           const std::array<Eigen::Vector2d, 4>& c) {
    found[frame] += 1;
    const auto it = truth.find(id);
    if (it == truth.end()) return;
    for (std::size_t k = 0; k < 4; ++k) {
      sum_sq += (c[k] - it->second[k]).squaredNorm();
      corners += 1;
    }
  }
  void visit(std::size_t frame) { visits[frame] += 1; }
  [[nodiscard]] double markers_per_frame() const {
    double sum = 0, n = 0;
    for (std::size_t f = 0; f < found.size(); ++f) {
      if (visits[f] > 0) {
        sum += found[f] / visits[f];
        n += 1;
      }
    }
    return n > 0 ? sum / n : 0.0;
  }
  void report(benchmark::State& state) const {
    state.counters["markers"] = markers_per_frame();
    state.counters["corner_rms_px"] = corners > 0 ? std::sqrt(sum_sq / corners) : 0.0;
  }
};

void track(benchmark::State& state, const tracking::MarkerTrackerOptions& options) {
  cv::setNumThreads(1);
  const Scene& s = scene(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  auto tracker = tracking::MarkerTracker::create(s.tools, s.camera.intrinsics(), options);
  std::size_t f = 0, both_ok = 0, frames = 0, full = 0;
  Accuracy accuracy;
  for (auto _ : state) {
    auto frame = tracker->track(s.images[f], Clock::time_point{});
    benchmark::DoNotOptimize(frame);
    state.PauseTiming();
    if (frame && frame->tools[0].status == ToolStatus::ok && frame->tools[1].status == ToolStatus::ok) ++both_ok;
    if (frame) {
      full += frame->full_search ? 1 : 0;
      for (const auto& m : frame->markers) accuracy.add(f, s.truth[f], m.id, m.corners_px);
    }
    accuracy.visit(f);
    ++frames;
    f = (f + 1) % s.images.size();
    state.ResumeTiming();
  }
  state.counters["both_ok"] = static_cast<double>(both_ok) / static_cast<double>(frames);
  if (both_ok != frames) state.SkipWithError("wrong answer: both tools must be tracked in every frame");
  accuracy.report(state);
  state.counters["full_search"] = static_cast<double>(full) / static_cast<double>(frames);
  state.counters["fps"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

void detect_opencv(benchmark::State& state) {
  cv::setNumThreads(1);
  const Scene& s = scene(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  const auto dictionary = cv::aruco::getPredefinedDictionary(cv::aruco::DICT_4X4_50);
  const auto params = cv::aruco::DetectorParameters::create();
  std::vector<std::vector<cv::Point2f>> corners;
  std::vector<int> ids;
  std::size_t f = 0, frames = 0;
  Accuracy accuracy;
  for (auto _ : state) {
    cv::aruco::detectMarkers(s.images[f], dictionary, corners, ids, params);
    benchmark::DoNotOptimize(ids.data());
    state.PauseTiming();
    for (std::size_t i = 0; i < ids.size(); ++i) {
      std::array<Eigen::Vector2d, 4> c;
      for (std::size_t k = 0; k < 4; ++k) c[k] = Eigen::Vector2d(corners[i][k].x, corners[i][k].y);
      accuracy.add(f, s.truth[f], ids[i], c);
    }
    accuracy.visit(f);
    ++frames;
    f = (f + 1) % s.images.size();
    state.ResumeTiming();
  }
  if (accuracy.markers_per_frame() < 2.0) state.SkipWithError("wrong answer: the visible markers must be found");
  accuracy.report(state);
  state.counters["fps"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

// ignav's default: search near the last positions, full-image search every 10th frame.
tracking::MarkerTrackerOptions search(bool near_last, bool aruco3) {
  tracking::MarkerTrackerOptions o;
  o.search_near_last = near_last;
  o.aruco3 = aruco3;
  return o;
}

void BM_TrackFrame_Ours(benchmark::State& state) { track(state, search(true, false)); }
void BM_TrackFrame_OpenCvDetectMarkers(benchmark::State& state) { detect_opencv(state); }
// Every frame searched whole: the cost when the tools are not where they were.
void BM_TrackFullFrame_Ours(benchmark::State& state) { track(state, search(false, false)); }
void BM_TrackFullFrame_OpenCvDetectMarkers(benchmark::State& state) { detect_opencv(state); }
// OpenCV 4.6's aruco3 candidate search, whole frames.
void BM_TrackAruco3_Ours(benchmark::State& state) { track(state, search(false, true)); }
void BM_TrackAruco3_OpenCvDetectMarkers(benchmark::State& state) { detect_opencv(state); }
// Both.
void BM_TrackNearLastAruco3_Ours(benchmark::State& state) { track(state, search(true, true)); }
void BM_TrackNearLastAruco3_OpenCvDetectMarkers(benchmark::State& state) { detect_opencv(state); }

#define IGNAV_FRAME_SIZES(b) BENCHMARK(b)->Args({640, 480})->Args({1280, 720})->Unit(benchmark::kMillisecond)
IGNAV_FRAME_SIZES(BM_TrackFrame_Ours);
IGNAV_FRAME_SIZES(BM_TrackFrame_OpenCvDetectMarkers);
IGNAV_FRAME_SIZES(BM_TrackFullFrame_Ours);
IGNAV_FRAME_SIZES(BM_TrackFullFrame_OpenCvDetectMarkers);
IGNAV_FRAME_SIZES(BM_TrackAruco3_Ours);
IGNAV_FRAME_SIZES(BM_TrackAruco3_OpenCvDetectMarkers);
IGNAV_FRAME_SIZES(BM_TrackNearLastAruco3_Ours);
IGNAV_FRAME_SIZES(BM_TrackNearLastAruco3_OpenCvDetectMarkers);

// ------------------------------------------------------------------------------------------------
// A busy scene, as a user's recording gives it: two flat plates of four 40 mm markers each (8
// DICT_4X4_50 markers, 25-54 px sides at 640x480), both moving on smooth sinusoids (up to about
// 175 mm/s at 30 Hz), stored as PNG files: every frame is decoded inside the timing. The peer is
// what a user writes with bare OpenCV: imdecode, detectMarkers with sub-pixel corner refinement,
// solvePnP per plate on its 16 corners. Counted: markers per frame and the error of the relative
// pose T_A_B against the truth (mm, at plate B's centre), so speed is not bought with either.
// ------------------------------------------------------------------------------------------------

io::ToolDefinition plate(std::string name, int first_id) {
  io::ToolDefinition tool{std::move(name), "DICT_4X4_50", {}, std::nullopt};
  for (int k = 0; k < 4; ++k) {
    Rigid3 T = Rigid3::Identity();
    T.translation() = Eigen::Vector3d(k % 2 == 0 ? -27.5 : 27.5, k < 2 ? -27.5 : 27.5, 0);
    tool.markers.push_back(io::MarkerDefinition{first_id + k, 40.0, T});
  }
  return tool;
}

struct BusyScene {
  sim::PinholeCamera camera;
  std::vector<io::ToolDefinition> tools;
  std::vector<std::vector<std::uint8_t>> png;  ///< the frames as stored
  std::vector<Rigid3> T_a_b_true;
};

constexpr int kBusyFrames = 60;  // 2 s of a periodic motion at 30 Hz

const BusyScene& busy_scene() {
  static const BusyScene s = [] {
    BusyScene b;
    b.camera = sim::PinholeCamera::webcam(640, 480);
    b.tools = {plate("A", 0), plate("B", 4)};
    auto renderer = sim::CameraRenderer::create(b.camera);
    for (int f = 0; f < kBusyFrames; ++f) {
      const double phase = 2 * std::numbers::pi * f / kBusyFrames;
      std::vector<sim::PrintedSheet> sheets;
      std::array<Rigid3, 2> T{};
      for (int t = 0; t < 2; ++t) {
        // Facing the camera (the sheet's z towards it), tilted up to 35 degrees, one plate near
        // (about 450 mm) and one far (about 800 mm), sliding across the view.
        T[t].linear() = so3_exp(Eigen::Vector3d(std::numbers::pi, 0, 0)) *
                        so3_exp(Eigen::Vector3d(0.45 * std::sin(phase + t), 0.4 * std::cos(2 * phase + t), 0.3 * std::sin(phase)));
        T[t].translation() = t == 0 ? Eigen::Vector3d(-90 + 55 * std::sin(phase), 30 * std::cos(phase), 450 + 40 * std::sin(2 * phase))
                                    : Eigen::Vector3d(150 + 70 * std::cos(phase), -40 + 25 * std::sin(2 * phase), 800 + 60 * std::cos(phase));
        for (const auto& m : b.tools[static_cast<std::size_t>(t)].markers) {
          sheets.push_back(*sim::aruco_marker_sheet("DICT_4X4_50", m.id, m.size_mm, T[t] * m.T_tool_marker));
        }
      }
      const auto shot = renderer->render(sheets, Rigid3::Identity());
      std::vector<std::uint8_t> bytes;
      cv::imencode(".png", shot.image, bytes);
      b.png.push_back(std::move(bytes));
      b.T_a_b_true.push_back(T[0].inverse() * T[1]);
    }
    return b;
  }();
  return s;
}

/// The relative pose's error at plate B's centre (mm).
double relative_error_mm(const Rigid3& T_a_b, const Rigid3& truth) { return (T_a_b.translation() - truth.translation()).norm(); }

void report_busy(benchmark::State& state, std::vector<double>& errors, double markers, std::size_t frames, std::size_t both) {
  std::sort(errors.begin(), errors.end());
  state.counters["markers"] = markers / static_cast<double>(frames);
  state.counters["both_ok"] = static_cast<double>(both) / static_cast<double>(frames);
  state.counters["rel_err_median_mm"] = errors.empty() ? 0.0 : errors[errors.size() / 2];
  state.counters["rel_err_p95_mm"] = errors.empty() ? 0.0 : errors[errors.size() * 95 / 100];
  state.counters["fps"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

void BM_BusyPlates_Ours(benchmark::State& state) {
  cv::setNumThreads(1);
  const BusyScene& s = busy_scene();
  auto tracker = tracking::MarkerTracker::create(s.tools, s.camera.intrinsics());
  std::size_t f = 0, frames = 0, both = 0;
  double markers = 0;
  std::vector<double> errors;
  for (auto _ : state) {
    const auto image = tracking::decode_image(s.png[f]);
    if (!image) {
      state.SkipWithError(image.error().message.c_str());
      break;
    }
    auto frame = tracker->track(*image, Clock::time_point{});
    benchmark::DoNotOptimize(frame);
    state.PauseTiming();
    if (frame) {
      markers += static_cast<double>(frame->markers.size());
      if (frame->tools[0].status == ToolStatus::ok && frame->tools[1].status == ToolStatus::ok) {
        ++both;
        errors.push_back(relative_error_mm(frame->tools[0].T_camera_tool.inverse() * frame->tools[1].T_camera_tool, s.T_a_b_true[f]));
      }
    }
    ++frames;
    f = (f + 1) % s.png.size();
    state.ResumeTiming();
  }
  if (both != frames) state.SkipWithError("wrong answer: both plates must be tracked in every frame");
  report_busy(state, errors, markers, frames, both);
}

void BM_BusyPlates_OpenCvSubpixPnp(benchmark::State& state) {
  cv::setNumThreads(1);
  const BusyScene& s = busy_scene();
  const auto dictionary = cv::aruco::getPredefinedDictionary(cv::aruco::DICT_4X4_50);
  const auto params = cv::aruco::DetectorParameters::create();
  params->cornerRefinementMethod = cv::aruco::CORNER_REFINE_SUBPIX;
  const cv::Mat K = s.camera.K(), D = s.camera.D();
  std::vector<std::vector<cv::Point2f>> corners;
  std::vector<int> ids;
  std::size_t f = 0, frames = 0, both = 0;
  double markers = 0;
  std::vector<double> errors;
  for (auto _ : state) {
    const cv::Mat image = cv::imdecode(s.png[f], cv::IMREAD_GRAYSCALE);
    cv::aruco::detectMarkers(image, dictionary, corners, ids, params);
    std::array<Rigid3, 2> T{};
    std::array<bool, 2> ok{false, false};
    for (std::size_t t = 0; t < 2; ++t) {
      std::vector<cv::Point3f> object;
      std::vector<cv::Point2f> pixels;
      for (std::size_t i = 0; i < ids.size(); ++i) {
        for (const auto& m : s.tools[t].markers) {
          if (m.id != ids[i]) continue;
          const double h = m.size_mm / 2;
          const std::array<Eigen::Vector3d, 4> local{Eigen::Vector3d(-h, h, 0), Eigen::Vector3d(h, h, 0), Eigen::Vector3d(h, -h, 0), Eigen::Vector3d(-h, -h, 0)};
          for (std::size_t k = 0; k < 4; ++k) {
            const Eigen::Vector3d p = m.T_tool_marker * local[k];
            object.emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z()));
            pixels.push_back(corners[i][k]);
          }
        }
      }
      if (object.size() < 4) continue;
      cv::Mat rvec, tvec;
      if (!cv::solvePnP(object, pixels, K, D, rvec, tvec)) continue;
      cv::Mat R;
      cv::Rodrigues(rvec, R);
      Rigid3 P = Rigid3::Identity();
      for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) P.linear()(r, c) = R.at<double>(r, c);
        P.translation()(r) = tvec.at<double>(r);
      }
      T[t] = P;
      ok[t] = true;
    }
    benchmark::DoNotOptimize(T);
    state.PauseTiming();
    markers += static_cast<double>(ids.size());
    if (ok[0] && ok[1]) {
      ++both;
      errors.push_back(relative_error_mm(T[0].inverse() * T[1], s.T_a_b_true[f]));
    }
    ++frames;
    f = (f + 1) % s.png.size();
    state.ResumeTiming();
  }
  if (markers / static_cast<double>(frames) < 6.0) state.SkipWithError("wrong answer: the visible markers must be found");
  report_busy(state, errors, markers, frames, both);
}

// Where the time goes: the PNG decoding alone (OpenCV's and ours), and ours on frames decoded beforehand.
void BM_BusyPlatesDecode_OpenCv(benchmark::State& state) {
  const BusyScene& s = busy_scene();
  std::size_t f = 0;
  for (auto _ : state) {
    const cv::Mat image = cv::imdecode(s.png[f], cv::IMREAD_GRAYSCALE);
    benchmark::DoNotOptimize(image.data);
    f = (f + 1) % s.png.size();
  }
}
void BM_BusyPlatesDecode_Ours(benchmark::State& state) {
  const BusyScene& s = busy_scene();
  std::size_t f = 0;
  for (auto _ : state) {
    const auto image = tracking::decode_image(s.png[f]);
    benchmark::DoNotOptimize(image);
    f = (f + 1) % s.png.size();
  }
}
void BM_BusyPlatesTrackDecoded_Only(benchmark::State& state) {
  cv::setNumThreads(1);
  const BusyScene& s = busy_scene();
  std::vector<cv::Mat> images;
  for (const auto& png : s.png) images.push_back(cv::imdecode(png, cv::IMREAD_GRAYSCALE));
  auto tracker = tracking::MarkerTracker::create(s.tools, s.camera.intrinsics());
  std::size_t f = 0, full = 0, frames = 0;
  for (auto _ : state) {
    auto frame = tracker->track(images[f], Clock::time_point{});
    benchmark::DoNotOptimize(frame);
    full += frame && frame->full_search ? 1 : 0;
    ++frames;
    f = (f + 1) % images.size();
  }
  state.counters["full_search"] = static_cast<double>(full) / static_cast<double>(frames);
}
void BM_BusyPlatesDetectDecoded_Only(benchmark::State& state) {
  cv::setNumThreads(1);
  const BusyScene& s = busy_scene();
  std::vector<cv::Mat> images;
  for (const auto& png : s.png) images.push_back(cv::imdecode(png, cv::IMREAD_GRAYSCALE));
  const auto dictionary = cv::aruco::getPredefinedDictionary(cv::aruco::DICT_4X4_50);
  const auto params = cv::aruco::DetectorParameters::create();
  std::vector<std::vector<cv::Point2f>> corners;
  std::vector<int> ids;
  std::size_t f = 0;
  for (auto _ : state) {
    cv::aruco::detectMarkers(images[f], dictionary, corners, ids, params);
    benchmark::DoNotOptimize(ids.data());
    f = (f + 1) % images.size();
  }
}
BENCHMARK(BM_BusyPlatesDecode_OpenCv)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_BusyPlatesDecode_Ours)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_BusyPlatesTrackDecoded_Only)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_BusyPlatesDetectDecoded_Only)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_BusyPlates_Ours)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_BusyPlates_OpenCvSubpixPnp)->Unit(benchmark::kMillisecond);

}  // namespace
