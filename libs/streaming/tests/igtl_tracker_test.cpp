// SPDX-License-Identifier: BSD-3-Clause
// The OpenIGTLink tracker against our own server: poses arrive as tracking frames, INVALID and
// stale poses are reported missing, and the server going away is a fault with its reason.
#include "ignav/streaming/igtl_tracker.hpp"

#include <thread>

#include <gtest/gtest.h>

#include "ignav/core/rigid.hpp"
#include "ignav/streaming/tracking_messages.hpp"

namespace ignav::streaming::igtl {
namespace {

using namespace std::chrono_literals;

TrackingFrame frame(double x, ToolStatus probe) {
  TrackingFrame f;
  f.tracker = FrameId{"Reference"};
  ToolPose stylus;
  stylus.tool = FrameId{"Stylus"};
  stylus.T_tracker_tool.translation() = Eigen::Vector3d(x, 2, 3);
  ToolPose p;
  p.tool = FrameId{"Probe"};
  p.status = probe;
  f.tools = {stylus, p};
  return f;
}

void send(Server& server, const TrackingFrame& f) {
  auto messages = tracking_messages(f, {});
  ASSERT_TRUE(messages);
  for (auto& m : *messages) server.broadcast(std::make_shared<const Bytes>(std::move(m)));
}

TEST(IgtlTracker, FramesFollowTheServerAndItsEndIsAFault) {
  ServerOptions so;
  so.port = 0;
  auto server = Server::start(so);
  ASSERT_TRUE(server);
  IgtlTrackerOptions o;
  o.port = (*server)->port();
  o.tools = {FrameId{"Stylus"}, FrameId{"Probe"}};
  o.validity = 200ms;
  IgtlTracker tracker(o);
  ASSERT_TRUE(tracker.connect());
  ASSERT_TRUE(tracker.start_tracking());
  for (int k = 0; k < 100 && (*server)->clients().empty(); ++k) std::this_thread::sleep_for(1ms);
  EXPECT_EQ(tracker.next_frame(50ms).error().code, Errc::timeout);  // nothing sent yet: no frame, still tracking
  EXPECT_EQ(tracker.state(), tracking::TrackerState::tracking);
  send(**server, frame(10, ToolStatus::out_of_view));
  auto f = tracker.next_frame(2s);
  ASSERT_TRUE(f) << f.error().message;
  ASSERT_EQ(f->tools.size(), 2u);
  // Both messages may not have arrived in the first frame; take frames until the stylus is there.
  for (int k = 0; k < 5 && f->tools[0].status != ToolStatus::ok; ++k) f = tracker.next_frame(1s);
  EXPECT_EQ(f->tools[0].status, ToolStatus::ok);
  EXPECT_NEAR(f->tools[0].T_tracker_tool.translation().x(), 10, 1e-5);
  EXPECT_NE(f->tools[1].status, ToolStatus::ok);  // sent as INVALID
  // Stale: nothing new for longer than the validity window, then one probe message.
  std::this_thread::sleep_for(300ms);
  TrackingFrame probe_only = frame(0, ToolStatus::ok);
  probe_only.tools.erase(probe_only.tools.begin());
  send(**server, probe_only);
  f = tracker.next_frame(2s);
  for (int k = 0; k < 5 && f && f->tools[1].status != ToolStatus::ok; ++k) f = tracker.next_frame(1s);
  ASSERT_TRUE(f);
  EXPECT_EQ(f->tools[0].status, ToolStatus::missing) << "a 300 ms old pose shown as current";
  EXPECT_EQ(f->tools[1].status, ToolStatus::ok);
  // The server goes away: a fault that names why (after any poses still in flight).
  (*server)->stop();
  auto end = tracker.next_frame(2s);
  for (int k = 0; k < 5 && end; ++k) end = tracker.next_frame(2s);
  ASSERT_FALSE(end);
  EXPECT_EQ(end.error().code, Errc::device);
  EXPECT_EQ(tracker.state(), tracking::TrackerState::fault);
  EXPECT_NE(end.error().message.find("ended"), std::string::npos) << end.error().message;
}

TEST(IgtlTracker, RefusesNoToolsAndNoServer) {
  IgtlTrackerOptions o;
  o.port = 1;  // nothing listens there
  EXPECT_FALSE(IgtlTracker(o).connect());
  o.tools = {FrameId{"Stylus"}};
  o.connect_timeout = 500ms;
  IgtlTracker t(o);
  const auto r = t.connect();
  ASSERT_FALSE(r);
  EXPECT_TRUE(r.error().code == Errc::device || r.error().code == Errc::timeout) << r.error().message;
}

}  // namespace
}  // namespace ignav::streaming::igtl
