// SPDX-License-Identifier: BSD-3-Clause
// A tracking frame as OpenIGTLink messages, the way PLUS sends them, so that 3D Slicer (OpenIGTLinkIF)
// shows the tools live: one TRANSFORM per tool, named with the wire name of the pose
// ("StylusToReference": T_reference_stylus), timestamped with the measurement's wall-clock time.
// With header version 2 each carries the metadata TransformStatus = OK or INVALID; a tool that is
// not seen is sent as INVALID with the identity, never with its last pose as if current. With
// version 1, which cannot say so, unseen tools are left out.
#pragma once

#include <span>
#include <vector>

#include "ignav/core/tracking_frame.hpp"
#include "ignav/streaming/igtl.hpp"

namespace ignav::streaming::igtl {

struct TrackingMessageOptions {
  std::uint16_t header_version = 2;
  /// Seconds since 1970 at which the frame was measured (the steady-clock stamp cannot say).
  double wall_time_s = 0.0;
};

/// invalid_argument when a wire name does not fit the header's 20 characters.
[[nodiscard]] Result<std::vector<Bytes>> tracking_messages(const TrackingFrame& frame, const TrackingMessageOptions& options);
/// Several frames measured together (a session's poses in the tracker, the reference and the
/// image), one message per pose, in order.
[[nodiscard]] Result<std::vector<Bytes>> tracking_messages(std::span<const TrackingFrame> frames, const TrackingMessageOptions& options);

/// A TRANSFORM message back to the pose it carries: the wire name split into frames, the status from
/// the metadata (OK when absent). Errc::protocol for another type or an unparsable name.
struct ReceivedPose {
  FrameId to;
  FrameId from;
  Rigid3 T_to_from = Rigid3::Identity();
  ToolStatus status = ToolStatus::ok;
  double wall_time_s = 0.0;
};
[[nodiscard]] Result<ReceivedPose> received_pose(const Message& message);

}  // namespace ignav::streaming::igtl
