// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/streaming/tracking_messages.hpp"

#include <fmt/format.h>

#include "ignav/core/rigid.hpp"

namespace ignav::streaming::igtl {

Result<std::vector<Bytes>> tracking_messages(const TrackingFrame& frame, const TrackingMessageOptions& o) {
  std::vector<Bytes> out;
  for (const auto& pose : frame.tools) {
    const bool seen = pose.status == ToolStatus::ok;
    if (!seen && o.header_version < 2) continue;
    Message m;
    m.header.version = o.header_version;
    m.header.type = "TRANSFORM";
    m.header.device_name = wire_name(frame.tracker, pose.tool);
    m.header.timestamp = to_wire_timestamp(o.wall_time_s);
    m.content = encode_transform(seen ? pose.T_tracker_tool.matrix() : Eigen::Matrix4d::Identity());
    if (o.header_version >= 2) m.metadata.push_back({"TransformStatus", 3, seen ? "OK" : "INVALID"});
    auto bytes = encode_message(m);
    if (!bytes) return std::unexpected(bytes.error());
    out.push_back(std::move(*bytes));
  }
  return out;
}

Result<std::vector<Bytes>> tracking_messages(std::span<const TrackingFrame> frames, const TrackingMessageOptions& options) {
  std::vector<Bytes> out;
  for (const auto& frame : frames) {
    auto m = tracking_messages(frame, options);
    if (!m) return std::unexpected(m.error());
    for (auto& b : *m) out.push_back(std::move(b));
  }
  return out;
}

Result<ReceivedPose> received_pose(const Message& m) {
  if (m.header.type != "TRANSFORM") return fail(Errc::protocol, fmt::format("a {} message is not a pose", m.header.type));
  const auto names = parse_wire_name(m.header.device_name);
  if (!names) return fail(Errc::protocol, fmt::format("device name '{}' is not a wire name like StylusToReference", m.header.device_name));
  auto T = decode_transform(m.content);
  if (!T) return std::unexpected(T.error());
  ReceivedPose p;
  p.to = names->to;
  p.from = names->from;
  p.wall_time_s = from_wire_timestamp(m.header.timestamp);
  for (const auto& item : m.metadata) {
    if (item.key == "TransformStatus" && item.value != "OK") p.status = ToolStatus::invalid;
  }
  if (p.status == ToolStatus::ok) {
    Rigid3 R;
    R.matrix() = *T;
    if (!is_rigid(R.matrix(), 1e-3)) return fail(Errc::protocol, fmt::format("{}: the transform is not rigid", m.header.device_name));
    // float32 on the wire: make the rotation orthonormal again.
    R.linear() = orthonormalize(R.linear());
    p.T_to_from = R;
  }
  return p;
}

}  // namespace ignav::streaming::igtl
