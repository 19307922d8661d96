// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/tracking/camera_tracker.hpp"

#include <glob.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <fstream>
#include <iterator>
#include <numbers>

#include <fmt/format.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "ignav/core/rigid.hpp"
#include "ignav/io/png_io.hpp"
#include "pacing.hpp"

namespace ignav::tracking {
namespace {

class VideoSource final : public CameraSource {
 public:
  VideoSource(std::string what, const LiveCameraOptions& options) : what_(std::move(what)), options_(options) {}
  Result<void> open() override {
    const bool index = !what_.empty() && std::all_of(what_.begin(), what_.end(), [](char c) { return std::isdigit(static_cast<unsigned char>(c)); });
    std::error_code ec;
    if (!index && what_.find("://") == std::string::npos && !std::filesystem::exists(what_, ec)) {
      return fail(Errc::not_found, fmt::format("no camera device or video file '{}'", what_));
    }
    const bool ok = index ? capture_.open(std::stoi(what_), cv::CAP_ANY) : capture_.open(what_, cv::CAP_ANY);
    if (!ok || !capture_.isOpened()) {
      return fail(Errc::not_found, fmt::format("cannot open camera or video '{}' (no such device or file, busy, or not a video)", what_));
    }
    if (options_.width > 0) capture_.set(cv::CAP_PROP_FRAME_WIDTH, options_.width);
    if (options_.height > 0) capture_.set(cv::CAP_PROP_FRAME_HEIGHT, options_.height);
    if (options_.fps > 0) capture_.set(cv::CAP_PROP_FPS, options_.fps);
    frames_ = 0;
    return {};
  }
  Result<Stamped<cv::Mat>> grab(std::chrono::milliseconds) override {
    cv::Mat image;
    if (!capture_.read(image) || image.empty()) {
      return fail(Errc::device, fmt::format("end of stream from '{}' after {} frames (the video ended or the camera was "
                                            "unplugged)",
                                            what_, frames_));
    }
    ++frames_;
    return Stamped<cv::Mat>{image, Clock::now()};
  }
  void close() noexcept override { capture_.release(); }
  std::string describe() const override { return fmt::format("camera/video '{}'", what_); }

 private:
  std::string what_;
  LiveCameraOptions options_;
  cv::VideoCapture capture_;
  std::size_t frames_ = 0;
};

class ImageSource final : public CameraSource {
 public:
  explicit ImageSource(std::string pattern) : pattern_(std::move(pattern)) {}
  Result<void> open() override {
    files_.clear();
    next_ = 0;
    std::error_code ec;
    if (std::filesystem::is_directory(pattern_, ec)) {
      for (const auto& e : std::filesystem::directory_iterator(pattern_)) {
        if (e.is_regular_file()) files_.push_back(e.path().string());
      }
    } else {
      glob_t g{};
      if (::glob(pattern_.c_str(), 0, nullptr, &g) == 0) {
        for (std::size_t i = 0; i < g.gl_pathc; ++i) files_.emplace_back(g.gl_pathv[i]);
      }
      globfree(&g);
    }
    std::sort(files_.begin(), files_.end());
    if (files_.empty()) return fail(Errc::not_found, fmt::format("no images match '{}'", pattern_));
    return {};
  }
  Result<Stamped<cv::Mat>> grab(std::chrono::milliseconds) override {
    if (next_ == files_.size()) return fail(Errc::device, fmt::format("end of stream: all {} images read", files_.size()));
    const std::string& file = files_[next_++];
    std::ifstream in(file, std::ios::binary);
    bytes_.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
    if (!in.good() && !in.eof()) return fail(Errc::device, fmt::format("{}: could not be read", file));
    auto image = decode_image(bytes_);
    if (!image) return fail(Errc::device, fmt::format("{}: {}", file, image.error().message));
    return Stamped<cv::Mat>{std::move(*image), Clock::now()};
  }
  std::string describe() const override { return fmt::format("images '{}'", pattern_); }

 private:
  std::string pattern_;
  std::vector<std::string> files_;
  std::size_t next_ = 0;
  std::vector<std::uint8_t> bytes_;
};

}  // namespace

Result<cv::Mat> decode_image(std::span<const std::uint8_t> bytes) {
  if (const auto png = io::read_png_header(bytes); png && png->decodable()) {
    cv::Mat image(png->height, png->width, CV_8UC(io::output_channels(*png, io::PngPixels::as_stored)));
    const std::span<std::uint8_t> pixels(image.data, image.total() * image.elemSize());
    if (auto ok = io::decode_png(bytes, io::PngPixels::as_stored, pixels); !ok) return std::unexpected(ok.error());
    return image;
  }
  const cv::Mat wrapped(1, static_cast<int>(bytes.size()), CV_8UC1, const_cast<std::uint8_t*>(bytes.data()));
  cv::Mat image = cv::imdecode(wrapped, cv::IMREAD_ANYDEPTH | cv::IMREAD_ANYCOLOR);
  if (image.empty()) return fail(Errc::io, fmt::format("{} bytes that are not a readable image", bytes.size()));
  if (image.channels() == 4) cv::cvtColor(image, image, cv::COLOR_BGRA2BGR);
  if (image.depth() != CV_8U) image.convertTo(image, CV_8U, image.depth() == CV_16U ? 1.0 / 256 : 1.0);
  return image;
}

std::unique_ptr<CameraSource> video_source(std::string device_or_file, const LiveCameraOptions& options) {
  return std::make_unique<VideoSource>(std::move(device_or_file), options);
}

std::unique_ptr<CameraSource> image_source(std::string glob_or_folder) {
  return std::make_unique<ImageSource>(std::move(glob_or_folder));
}

Result<std::unique_ptr<SimulatedCameraSource>> SimulatedCameraSource::create(const sim::PinholeCamera& camera,
                                                                            std::vector<io::ToolDefinition> tools,
                                                                            const SimulatedSceneOptions& options) {
  if (tools.empty()) return fail(Errc::invalid_argument, "the simulated scene needs at least one tool");
  if (!(options.rate_hz > 0)) return fail(Errc::invalid_argument, fmt::format("rate {} Hz must be > 0", options.rate_hz));
  auto renderer = sim::CameraRenderer::create(camera, options.render);
  if (!renderer) return std::unexpected(renderer.error());
  return std::unique_ptr<SimulatedCameraSource>(new SimulatedCameraSource(std::move(*renderer), std::move(tools), options));
}

SimulatedCameraSource::SimulatedCameraSource(sim::CameraRenderer renderer, std::vector<io::ToolDefinition> tools,
                                             const SimulatedSceneOptions& options)
    : renderer_(std::move(renderer)), tools_(std::move(tools)), options_(options) {}

Result<void> SimulatedCameraSource::open() {
  frame_ = 0;
  start_ = Clock::now();
  loop_.clear();
  if (options_.loop_frames > 0) {
    for (int i = 0; i < options_.loop_frames; ++i) {
      auto shot = render_next(std::chrono::milliseconds(0), /*paced=*/false);
      if (!shot) return std::unexpected(shot.error());
      loop_.emplace_back(shot->value, truth_);
    }
    frame_ = 0;
  }
  return {};
}

Result<Stamped<cv::Mat>> SimulatedCameraSource::grab(std::chrono::milliseconds timeout) {
  if (loop_.empty()) return render_next(timeout, options_.realtime);
  const auto& [image, truth] = loop_[frame_++ % loop_.size()];
  truth_ = truth;
  return Stamped<cv::Mat>{image, Clock::now()};
}

Result<Stamped<cv::Mat>> SimulatedCameraSource::render_next(std::chrono::milliseconds timeout, bool paced) {
  if (paced) {
    // A camera does not wait for a slow reader: frames it could not deliver in time are dropped,
    // and the scene keeps the wall clock's time.
    const auto behind = std::chrono::duration<double>(Clock::now() - start_).count() * options_.rate_hz;
    if (behind > static_cast<double>(frame_) + 1.0) frame_ = static_cast<std::size_t>(behind);
  }
  const double t = static_cast<double>(frame_) / options_.rate_hz;
  const auto due = start_ + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(t));
  if (paced) {
    if (auto ok = detail::wait_until(due, timeout); !ok) return std::unexpected(ok.error());
  }
  ++frame_;
  // The reference lies still, tilted towards the camera; the other tools sway beside it.
  std::vector<sim::PrintedSheet> sheets;
  truth_.clear();
  std::size_t moving = 0;
  for (const io::ToolDefinition& tool : tools_) {
    Rigid3 T = Rigid3::Identity();
    if (const auto scripted = options_.motions.find(tool.name); scripted != options_.motions.end()) {
      T = scripted->second->T_tracker_tool(t);
    } else if (options_.reference && tool.name == *options_.reference) {
      T.linear() = so3_exp(Eigen::Vector3d(std::numbers::pi + 0.6, 0, 0));
      T.translation() = Eigen::Vector3d(-60, 40, 450);
    } else {
      const double phase = 1.3 * static_cast<double>(moving++) + 0.1 * options_.seed;
      T.linear() = so3_exp(Eigen::Vector3d(std::numbers::pi + 0.5 + 0.25 * std::sin(0.7 * t + phase),
                                           0.3 * std::sin(0.5 * t + 2 * phase), 0.4 * std::sin(0.3 * t + phase)));
      T.translation() = Eigen::Vector3d(50 + 40 * std::sin(0.4 * t + phase), -20 + 30 * std::cos(0.6 * t + phase),
                                        420 + 60 * std::sin(0.25 * t + phase));
    }
    truth_.push_back(T);
    for (const io::MarkerDefinition& m : tool.markers) {
      auto sheet = sim::aruco_marker_sheet(tool.dictionary, m.id, m.size_mm, T * m.T_tool_marker);
      if (!sheet) return std::unexpected(sheet.error());
      sheets.push_back(std::move(*sheet));
    }
  }
  const sim::RenderedImage shot = renderer_.render(sheets, Rigid3::Identity());
  return Stamped<cv::Mat>{shot.image, due};
}

std::vector<FrameId> CameraTracker::tools() const {
  std::vector<FrameId> out;
  for (const auto& t : tracker_.tools()) out.push_back(FrameId{t.name});
  return out;
}

Result<TrackingFrame> CameraTracker::do_next(std::chrono::milliseconds timeout) {
  auto image = source_->grab(timeout);
  if (!image) return std::unexpected(image.error());
  auto frame = tracker_.track(image->value, image->stamp);
  if (!frame) return fail(frame.error(), source_->describe() + ": ");
  last_ = std::move(*frame);
  if (observer_) observer_(image->value, *last_);
  return last_->tracking;
}

}  // namespace ignav::tracking
