// SPDX-License-Identifier: BSD-3-Clause
// Camera sources (a live camera, a video file, an image folder or glob, the simulated webcam) and
// the camera tracker that turns their frames into tool poses behind the Tracker interface.
#pragma once

#include <functional>

#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "ignav/core/stamped.hpp"
#include "ignav/sim/simulated_camera.hpp"
#include "ignav/sim/simulated_tracker.hpp"
#include "ignav/tracking/marker_tracker.hpp"
#include "ignav/tracking/tracker.hpp"

namespace ignav::tracking {

class CameraSource {
 public:
  virtual ~CameraSource() = default;
  [[nodiscard]] virtual Result<void> open() = 0;
  /// The next image. End of stream and an unplugged camera are Errc::device; nothing yet is timeout.
  [[nodiscard]] virtual Result<Stamped<cv::Mat>> grab(std::chrono::milliseconds timeout) = 0;
  virtual void close() noexcept {}
  [[nodiscard]] virtual std::string describe() const = 0;
};

struct LiveCameraOptions {
  int width = 0;  ///< 0: the camera's default
  int height = 0;
  double fps = 0;
};

/// A camera by index ("0") or device path ("/dev/video2"), or a video file, through OpenCV.
[[nodiscard]] std::unique_ptr<CameraSource> video_source(std::string device_or_file, const LiveCameraOptions& options = {});
/// Image files matching a glob ("frames/*.png") or in a folder, in name order, read with decode_image.
[[nodiscard]] std::unique_ptr<CameraSource> image_source(std::string glob_or_folder);

/// An image file's bytes as an 8-bit image (grey, or BGR for colour; alpha dropped): PNGs with
/// 8-bit samples through io::decode_png (one inflate over the whole stream), everything else through
/// cv::imdecode, with 16-bit samples scaled to 8. io when the bytes are not a readable image.
[[nodiscard]] Result<cv::Mat> decode_image(std::span<const std::uint8_t> bytes);

/// The simulated webcam looking at the tools: the reference (if any) still, 400 mm away; every other
/// tool moving freely beside it. Ground truth for each frame is kept.
struct SimulatedSceneOptions {
  std::optional<std::string> reference;
  double rate_hz = 30.0;
  sim::RenderOptions render;
  std::uint32_t seed = 1;
  bool realtime = false;
  /// With N > 0, N frames are rendered when the source opens and then served in a loop, stamped
  /// with the wall clock when grabbed: a camera that costs nothing, for measuring the tracker's
  /// own rate and latency.
  int loop_frames = 0;
  /// Tools that follow a scripted motion instead (T_camera_tool at the scene's time), by name: a
  /// pointer going through a session, a reference clamped to a phantom.
  std::map<std::string, std::shared_ptr<const sim::Motion>> motions;
};
class SimulatedCameraSource final : public CameraSource {
 public:
  [[nodiscard]] static Result<std::unique_ptr<SimulatedCameraSource>> create(const sim::PinholeCamera& camera,
                                                                            std::vector<io::ToolDefinition> tools,
                                                                            const SimulatedSceneOptions& options = {});
  Result<void> open() override;
  Result<Stamped<cv::Mat>> grab(std::chrono::milliseconds timeout) override;
  [[nodiscard]] std::string describe() const override { return "simulated webcam"; }
  /// T_camera_tool of every tool in the last frame, in tool order.
  [[nodiscard]] const std::vector<Rigid3>& truth() const { return truth_; }

 private:
  SimulatedCameraSource(sim::CameraRenderer renderer, std::vector<io::ToolDefinition> tools, const SimulatedSceneOptions& options);
  sim::CameraRenderer renderer_;
  std::vector<io::ToolDefinition> tools_;
  SimulatedSceneOptions options_;
  /// Renders the next frame of the scene; `paced` waits until its time on the wall clock.
  [[nodiscard]] Result<Stamped<cv::Mat>> render_next(std::chrono::milliseconds timeout, bool paced);
  std::vector<Rigid3> truth_;
  std::vector<std::pair<cv::Mat, std::vector<Rigid3>>> loop_;  ///< pre-rendered frames and their truth
  std::size_t frame_ = 0;
  Clock::time_point start_{};
};

/// Tracks tools in a camera's images. Poses are T_camera_tool, or T_reference_tool with a reference.
class CameraTracker final : public Tracker {
 public:
  CameraTracker(std::unique_ptr<CameraSource> source, MarkerTracker tracker)
      : source_(std::move(source)), tracker_(std::move(tracker)) {}
  [[nodiscard]] std::vector<FrameId> tools() const override;
  /// The full result of the last frame (markers, per-tool quality).
  [[nodiscard]] const std::optional<MarkerFrame>& last() const { return last_; }
  [[nodiscard]] CameraSource& source() { return *source_; }
  [[nodiscard]] const MarkerTracker& marker_tracker() const { return tracker_; }
  /// Called on the tracking thread with every image and what was found in it (a tracker view, a
  /// recording of the images). Set it before tracking starts; it must be quick and must not throw.
  using Observer = std::function<void(const cv::Mat& image, const MarkerFrame& frame)>;
  void set_observer(Observer observer) { observer_ = std::move(observer); }

 protected:
  Result<void> do_connect() override { return source_->open(); }
  Result<TrackingFrame> do_next(std::chrono::milliseconds timeout) override;
  void do_disconnect() noexcept override { source_->close(); }

 private:
  std::unique_ptr<CameraSource> source_;
  MarkerTracker tracker_;
  std::optional<MarkerFrame> last_;
  Observer observer_;
};

}  // namespace ignav::tracking
