// SPDX-License-Identifier: BSD-3-Clause
// Tracking recordings as PLUS sequence files: MetaImage (.igs.mha, .mha, .mhd + raw) and NRRD
// (.seq.nrrd, .igs.nrrd), with or without image data. Per frame: <Name>Transform (16 numbers,
// row-major, mm), <Name>TransformStatus (OK, MISSING, OUT_OF_VIEW, INVALID), Timestamp (s), and any
// other custom field. 3D Slicer (Sequences) and PLUS read these files.
#pragma once

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "ignav/core/result.hpp"
#include "ignav/core/scalar_type.hpp"
#include "ignav/core/tracking_frame.hpp"

namespace ignav::io {

struct SequenceTransform {
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();  ///< T_to_from for the frames in the name; mm
  ToolStatus status = ToolStatus::ok;
};

struct SequenceFrame {
  double timestamp_s = 0.0;
  std::map<std::string, SequenceTransform> transforms;  ///< key: wire name, e.g. "StylusToTracker"
  std::map<std::string, std::string> fields;            ///< other per-frame fields (FrameNumber, ...)
};

/// Image data of a sequence, one frame after another (empty when the recording has no images).
struct SequenceImages {
  std::size_t width = 0;
  std::size_t height = 0;
  ScalarType type = ScalarType::uint8;
  std::vector<std::uint8_t> pixels;  ///< frames * height * width * bytes per pixel, little-endian
};

struct Sequence {
  std::vector<SequenceFrame> frames;
  SequenceImages images;
  std::map<std::string, std::string> header;  ///< header fields that are not per-frame, as read
  /// False when the file was cut short (a recording killed before it was closed): every frame that
  /// was completely written is kept, and this flag says that the end is missing.
  bool complete = true;

  /// Transform names that appear in any frame, sorted.
  [[nodiscard]] std::vector<std::string> transform_names() const;
};

/// Reads by extension. io for truncated image data or a wrong magic; invalid_argument for a frame
/// without a Timestamp (in a complete file), bad matrices (the frame and field named), NaN/Inf, or
/// sizes that do not match the frame count.
[[nodiscard]] Result<Sequence> read_sequence(const std::filesystem::path& path);

/// Writes the whole sequence at once (.igs.mha/.mha with LOCAL data, or .seq.nrrd/.igs.nrrd).
[[nodiscard]] Result<void> write_sequence(const std::filesystem::path& path, const Sequence& sequence);

/// Appends frames to a transform-only .igs.mha/.mha as they arrive, flushing each one to the
/// operating system, so a process killed mid-recording leaves a file that read_sequence reads back
/// with every flushed frame (and complete = false). close() (or the destructor) finishes the header.
class SequenceWriter {
 public:
  [[nodiscard]] static Result<SequenceWriter> open(const std::filesystem::path& path);
  SequenceWriter(SequenceWriter&& other) noexcept;
  SequenceWriter& operator=(SequenceWriter&& other) noexcept;
  SequenceWriter(const SequenceWriter&) = delete;
  SequenceWriter& operator=(const SequenceWriter&) = delete;
  ~SequenceWriter();

  [[nodiscard]] Result<void> append(const SequenceFrame& frame);
  [[nodiscard]] Result<void> close();
  [[nodiscard]] std::size_t frames_written() const { return frames_; }

 private:
  SequenceWriter(std::FILE* file, std::filesystem::path path, long dim_size_offset);
  std::FILE* file_ = nullptr;
  std::filesystem::path path_;
  long dim_size_offset_ = 0;  ///< where the frame count placeholder sits in the header
  std::size_t frames_ = 0;
};

/// A TrackingFrame as a sequence frame: each tool becomes "<Tool>To<Tracker>Transform" and its status.
[[nodiscard]] SequenceFrame to_sequence_frame(const TrackingFrame& frame, double timestamp_s);
/// Several frames measured together (poses in the tracker, in a tool, in the image) as one
/// recorded frame; a later frame's pose of the same name replaces an earlier one's.
[[nodiscard]] SequenceFrame to_sequence_frame(std::span<const TrackingFrame> frames, double timestamp_s);

}  // namespace ignav::io
