// SPDX-License-Identifier: BSD-3-Clause
// Tracking frames to PLUS-style TRANSFORM messages and back: names, statuses, and an unseen tool
// never sent with a pose.
#include "ignav/streaming/tracking_messages.hpp"

#include <gtest/gtest.h>

#include "ignav/core/rigid.hpp"

namespace ignav::streaming::igtl {
namespace {

TrackingFrame frame() {
  TrackingFrame f;
  f.tracker = FrameId{"Reference"};
  ToolPose stylus;
  stylus.tool = FrameId{"Stylus"};
  stylus.T_tracker_tool.linear() = so3_exp(Eigen::Vector3d(0.1, -0.4, 0.9));
  stylus.T_tracker_tool.translation() = Eigen::Vector3d(12, -3, 250);
  ToolPose probe;
  probe.tool = FrameId{"Probe"};
  probe.status = ToolStatus::out_of_view;
  probe.T_tracker_tool.translation() = Eigen::Vector3d(99, 99, 99);  // a stale value that must not travel
  f.tools = {stylus, probe};
  return f;
}

TEST(TrackingMessages, VersionTwoSaysWhichToolsAreSeen) {
  const auto messages = tracking_messages(frame(), {.header_version = 2, .wall_time_s = 1765756800.5});
  ASSERT_TRUE(messages) << messages.error().message;
  ASSERT_EQ(messages->size(), 2u);
  const auto first = decode_message((*messages)[0]);
  ASSERT_TRUE(first);
  EXPECT_EQ(first->header.device_name, "StylusToReference");
  const auto p = received_pose(*first);
  ASSERT_TRUE(p);
  EXPECT_EQ(p->to.name, "Reference");
  EXPECT_EQ(p->from.name, "Stylus");
  EXPECT_EQ(p->status, ToolStatus::ok);
  EXPECT_NEAR(p->wall_time_s, 1765756800.5, 1e-6);
  EXPECT_LT(translation_distance_mm(p->T_to_from, frame().tools[0].T_tracker_tool), 1e-4);
  EXPECT_LT(rotation_angle_rad(p->T_to_from, frame().tools[0].T_tracker_tool), 1e-6);
  const auto second = decode_message((*messages)[1]);
  ASSERT_TRUE(second);
  EXPECT_EQ(second->header.device_name, "ProbeToReference");
  ASSERT_EQ(second->metadata.size(), 1u);
  EXPECT_EQ(second->metadata[0].key, "TransformStatus");
  EXPECT_EQ(second->metadata[0].value, "INVALID");
  const auto q = received_pose(*second);
  ASSERT_TRUE(q);
  EXPECT_EQ(q->status, ToolStatus::invalid);
  EXPECT_EQ((*decode_transform(second->content))(0, 3), 0.0) << "the stale pose was sent";
}

TEST(TrackingMessages, VersionOneLeavesUnseenToolsOut) {
  const auto messages = tracking_messages(frame(), {.header_version = 1, .wall_time_s = 0});
  ASSERT_TRUE(messages);
  ASSERT_EQ(messages->size(), 1u);
  EXPECT_EQ(decode_message((*messages)[0])->header.device_name, "StylusToReference");
}

TEST(TrackingMessages, BadInput) {
  TrackingFrame f = frame();
  f.tools[0].tool = FrameId{"AVeryLongToolNameIndeed"};  // "...ToReference" exceeds 20 characters
  EXPECT_FALSE(tracking_messages(f, {}));
  Message m;
  m.header.type = "STRING";
  EXPECT_EQ(received_pose(m).error().code, Errc::protocol);
  m.header.type = "TRANSFORM";
  m.header.device_name = "nonsense";
  m.content = encode_transform(Eigen::Matrix4d::Identity());
  EXPECT_EQ(received_pose(m).error().code, Errc::protocol);
  m.header.device_name = "StylusToReference";
  Eigen::Matrix4d sheared = Eigen::Matrix4d::Identity();
  sheared(0, 1) = 0.5;
  m.content = encode_transform(sheared);
  EXPECT_EQ(received_pose(m).error().code, Errc::protocol);
}

}  // namespace
}  // namespace ignav::streaming::igtl
