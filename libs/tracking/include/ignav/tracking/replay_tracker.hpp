// SPDX-License-Identifier: BSD-3-Clause
// A tracker that needs no hardware: replay of a PLUS recording.
#pragma once

#include <filesystem>
#include <optional>

#include "ignav/io/sequence_io.hpp"
#include "ignav/tracking/tracker.hpp"

namespace ignav::tracking {

struct ReplayOptions {
  FrameId tracker{"Tracker"};  ///< tools are the transforms named "<Tool>To<tracker>"
  bool realtime = false;       ///< pace frames by their timestamps (else as fast as asked)
};

/// Plays a recording back frame by frame. Frame stamps are the connect() time plus each frame's
/// timestamp relative to the first. The end of the recording is the end of stream (a fault).
class ReplayTracker final : public Tracker {
 public:
  /// invalid_argument when the recording holds no "<Tool>To<tracker>" transform (the names found
  /// are listed).
  [[nodiscard]] static Result<std::unique_ptr<ReplayTracker>> create(io::Sequence recording, const ReplayOptions& options = {});
  [[nodiscard]] static Result<std::unique_ptr<ReplayTracker>> open(const std::filesystem::path& path,
                                                                   const ReplayOptions& options = {});
  [[nodiscard]] std::vector<FrameId> tools() const override { return tools_; }

 protected:
  Result<void> do_connect() override;
  Result<TrackingFrame> do_next(std::chrono::milliseconds timeout) override;

 private:
  ReplayTracker(io::Sequence recording, const ReplayOptions& options, std::vector<FrameId> tools);
  io::Sequence recording_;
  ReplayOptions options_;
  std::vector<FrameId> tools_;
  std::size_t next_ = 0;
  Clock::time_point start_{};
};

}  // namespace ignav::tracking
