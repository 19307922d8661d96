// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/tracking/replay_tracker.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "ignav/core/rigid.hpp"
#include "ignav/tracking/pacing.hpp"

namespace ignav::tracking {

Result<std::unique_ptr<ReplayTracker>> ReplayTracker::create(io::Sequence recording, const ReplayOptions& options) {
  std::vector<FrameId> tools;
  const std::vector<std::string> names = recording.transform_names();
  for (const std::string& name : names) {
    const auto frames = parse_wire_name(name);
    if (frames && frames->to == options.tracker) tools.push_back(frames->from);
  }
  if (tools.empty()) {
    return fail(Errc::invalid_argument,
                fmt::format("the recording has no '<Tool>To{}' transform; it holds: {}", options.tracker.name,
                            names.empty() ? std::string("none") : fmt::format("{}", fmt::join(names, ", "))));
  }
  return std::unique_ptr<ReplayTracker>(new ReplayTracker(std::move(recording), options, std::move(tools)));
}

Result<std::unique_ptr<ReplayTracker>> ReplayTracker::open(const std::filesystem::path& path, const ReplayOptions& options) {
  auto recording = io::read_sequence(path);
  if (!recording) return std::unexpected(recording.error());
  auto tracker = create(std::move(*recording), options);
  if (!tracker) return fail(tracker.error(), path.string() + ": ");
  return tracker;
}

ReplayTracker::ReplayTracker(io::Sequence recording, const ReplayOptions& options, std::vector<FrameId> tools)
    : recording_(std::move(recording)), options_(options), tools_(std::move(tools)) {}

Result<void> ReplayTracker::do_connect() {
  next_ = 0;
  start_ = Clock::now();
  return {};
}

Result<TrackingFrame> ReplayTracker::do_next(std::chrono::milliseconds timeout) {
  if (next_ == recording_.frames.size()) {
    return fail(Errc::device, fmt::format("end of stream: all {} frames of the recording have been replayed{}",
                                          recording_.frames.size(), recording_.complete ? "" : " (it was cut short)"));
  }
  const io::SequenceFrame& f = recording_.frames[next_];
  const double t0 = recording_.frames.front().timestamp_s;
  const auto stamp = start_ + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(f.timestamp_s - t0));
  if (options_.realtime) {
    if (auto ok = wait_until(stamp, timeout); !ok) return std::unexpected(ok.error());
  }
  ++next_;
  TrackingFrame out;
  out.stamp = stamp;
  out.tracker = options_.tracker;
  for (const FrameId& tool : tools_) {
    ToolPose pose{tool, Rigid3::Identity(), ToolStatus::missing, 0.0};
    const auto it = f.transforms.find(wire_name(options_.tracker, tool));
    if (it != f.transforms.end()) {
      pose.status = it->second.status;
      if (pose.status == ToolStatus::ok) {
        // Recordings cross a process boundary: validate before the pose enters the system.
        auto rigid = to_rigid(it->second.T);
        if (!rigid) {
          pose.status = ToolStatus::invalid;
        } else {
          pose.T_tracker_tool = *rigid;
        }
      }
    }
    out.tools.push_back(pose);
  }
  return out;
}

}  // namespace ignav::tracking
