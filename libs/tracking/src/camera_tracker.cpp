// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/io/file_list.hpp"
#include "ignav/tracking/camera_tracker.hpp"


#include <algorithm>
#include <cctype>
#include <cmath>
#include <fstream>
#include <iterator>
#include <limits>
#include <numbers>

#include <fmt/format.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "ignav/core/rigid.hpp"
#include "ignav/io/png_io.hpp"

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
    next_ = 0;
    auto files = io::list_files(pattern_, "the image source");  // natural order: frame2 before frame10
    if (!files) return fail(Errc::not_found, fmt::format("no images match '{}'", pattern_));
    files_ = std::move(*files);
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
  // OpenCV asserts (throws) on an empty buffer and takes its size as an int.
  if (bytes.empty() || bytes.size() > static_cast<std::size_t>(std::numeric_limits<int>::max())) {
    return fail(Errc::io, fmt::format("{} bytes: not a readable image (expected 1 byte to 2 GiB)", bytes.size()));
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
