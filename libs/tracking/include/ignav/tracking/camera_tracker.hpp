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
