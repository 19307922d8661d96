// SPDX-License-Identifier: BSD-3-Clause
// The page's commands: what the page sends is read as it means it, and anything else (the
// messages that once aborted `ignav navigate` among them) is an error naming the field.
#include "ignav/streaming/viewer_command.hpp"

#include <random>
#include <string>

#include <gtest/gtest.h>

namespace {

using namespace ignav::streaming::web;

TEST(ViewerCommand, ReadsWhatThePageSends) {
  auto w = parse_viewer_command(R"({"command":"workflow","action":"registration.start","label":"F-2"})");
  ASSERT_TRUE(w) << w.error().message;
  ASSERT_TRUE(std::holds_alternative<WorkflowCommand>(*w));
  EXPECT_EQ(std::get<WorkflowCommand>(*w).action, "registration.start");
  EXPECT_EQ(std::get<WorkflowCommand>(*w).label, "F-2");
  EXPECT_EQ(command_name(*w), "workflow");

  auto bare = parse_viewer_command(R"({"command":"workflow","action":"pivot.start"})");
  ASSERT_TRUE(bare) << bare.error().message;
  EXPECT_EQ(std::get<WorkflowCommand>(*bare).label, "");

  auto occlude = parse_viewer_command(R"({"command":"sim.occlude","seconds":3})");
  ASSERT_TRUE(occlude) << occlude.error().message;
  EXPECT_DOUBLE_EQ(std::get<SimOccludeCommand>(*occlude).duration.count(), 3.0);

  auto freeze = parse_viewer_command(R"({"command":"sim.freeze"})");
  ASSERT_TRUE(freeze) << freeze.error().message;
  EXPECT_DOUBLE_EQ(std::get<SimFreezeCommand>(*freeze).duration.count(), 2.0) << "the default";

  auto touch = parse_viewer_command(R"({"command":"sim.touch","hotspot":"Next","seconds":0.5})");
  ASSERT_TRUE(touch) << touch.error().message;
  EXPECT_EQ(std::get<SimTouchCommand>(*touch).hotspot, "Next");
  EXPECT_DOUBLE_EQ(std::get<SimTouchCommand>(*touch).duration.count(), 0.5);
  EXPECT_EQ(command_name(*touch), "sim.touch");

  for (const auto action : kWorkflowActions) {
    const auto c = parse_viewer_command(R"({"command":"workflow","action":")" + std::string(action) + "\"}");
    EXPECT_TRUE(c) << action;
  }
}

// The three messages of the hostile-input sweep that ended the process with SIGABRT.
TEST(ViewerCommand, TheMessagesThatAbortedTheNavigatorAreErrors) {
  const auto a = parse_viewer_command(R"({"command":5})");
  ASSERT_FALSE(a);
  EXPECT_EQ(a.error().code, ignav::Errc::protocol);
  EXPECT_NE(a.error().message.find("'command' (a string"), std::string::npos) << a.error().message;
  EXPECT_NE(a.error().message.find("got 5"), std::string::npos) << a.error().message;

  const auto b = parse_viewer_command(R"({"command":"sim.occlude","seconds":"x"})");
  ASSERT_FALSE(b);
  EXPECT_EQ(b.error().code, ignav::Errc::invalid_argument);
  EXPECT_NE(b.error().message.find("'seconds' must be a number from 0 to 60, got \"x\""), std::string::npos) << b.error().message;

  const auto c = parse_viewer_command(R"({"command":"workflow","action":5})");
  ASSERT_FALSE(c);
  EXPECT_NE(c.error().message.find("'action' must be a string"), std::string::npos) << c.error().message;
}

TEST(ViewerCommand, RefusesWrongTypesRangesAndUnknownFields) {
  struct Case {
    const char* text;
    const char* says;
  };
  const Case cases[] = {
      {"", "not valid JSON"},
      {"{", "not valid JSON"},
      {"[1,2]", "must be a JSON object, got [1,2]"},
      {"\"workflow\"", "must be a JSON object"},
      {"null", "must be a JSON object"},
      {"{}", "got none"},
      {R"({"command":null})", "got null"},
      {R"({"command":"reboot"})", "unknown command \"reboot\""},
      {R"({"command":"workflow"})", "needs 'action'"},
      {R"({"command":"workflow","action":"format.disk"})", "unknown action \"format.disk\""},
      {R"({"command":"workflow","action":"cancel","label":7})", "'label' must be a string"},
      {R"({"command":"workflow","action":"cancel","extra":1})", "unknown field \"extra\""},
      {R"({"command":"sim.occlude","seconds":-1})", "got -1"},
      {R"({"command":"sim.occlude","seconds":61})", "got 61"},
      {R"({"command":"sim.occlude","seconds":1e400})", "not valid JSON"},  // nlohmann refuses a number past double's range
      {R"({"command":"sim.freeze","seconds":true})", "got true"},
      {R"({"command":"sim.freeze","seconds":[1]})", "got [1]"},
      {R"({"command":"sim.touch"})", "needs 'hotspot'"},
      {R"({"command":"sim.touch","hotspot":{"a":1}})", "'hotspot' must be a string"},
      {R"({"command":"sim.touch","hotspot":"Next","seconds":null})", "got null"},
  };
  for (const auto& c : cases) {
    const auto r = parse_viewer_command(c.text);
    ASSERT_FALSE(r) << c.text;
    EXPECT_NE(r.error().message.find(c.says), std::string::npos) << c.text << " -> " << r.error().message;
  }
  const auto long_label = parse_viewer_command(R"({"command":"workflow","action":"accuracy.start","label":")" + std::string(300, 'x') + "\"}");
  ASSERT_FALSE(long_label);
  EXPECT_NE(long_label.error().message.find("at most 256 bytes"), std::string::npos) << long_label.error().message;
  const auto huge = parse_viewer_command(std::string(70'000, ' '));
  ASSERT_FALSE(huge);
  EXPECT_NE(huge.error().message.find("70000 bytes"), std::string::npos) << huge.error().message;
}

TEST(ViewerCommand, BytesThatAreNotUtf8OrNestDeeplyAreErrors) {
  const auto bad_utf8 = parse_viewer_command("{\"command\":\"sim.touch\",\"hotspot\":\"\xff\xfe\"}");
  EXPECT_FALSE(bad_utf8);
  // 20,000 levels: nlohmann parses them, but printing the value in the error recursed past the
  // stack (AddressSanitizer found it). Refused before parsing, by depth.
  const auto deep = parse_viewer_command(std::string(20'000, '[') + std::string(20'000, ']'));
  ASSERT_FALSE(deep);
  EXPECT_EQ(deep.error().code, ignav::Errc::protocol);
  EXPECT_NE(deep.error().message.find("nests 20000 levels deep"), std::string::npos) << deep.error().message;
  const auto in_field = parse_viewer_command(R"({"command":"sim.touch","hotspot":)" + std::string(5000, '[') + std::string(5000, ']') + "}");
  ASSERT_FALSE(in_field);
  EXPECT_NE(in_field.error().message.find("levels deep"), std::string::npos) << in_field.error().message;
  // Brackets inside strings are text, not nesting.
  const auto label = parse_viewer_command(R"({"command":"workflow","action":"accuracy.start","label":"[[[[[[[[[[[[[[[[[[[[[[[[\"{{{{{{{{{{{{{{{{{{{"})");
  ASSERT_TRUE(label) << label.error().message;
}

// Seeded random mutations of good commands: every one is read or refused, never thrown.
TEST(ViewerCommand, MutatedCommandsAreReadOrRefused) {
  const std::string seeds[] = {R"({"command":"workflow","action":"registration.start","label":"F-2"})",
                               R"({"command":"sim.touch","hotspot":"Next","seconds":2})", R"({"command":"sim.occlude","seconds":3})"};
  std::mt19937 rng(20261218);
  int refused = 0;
  for (int i = 0; i < 20'000; ++i) {
    std::string text = seeds[static_cast<std::size_t>(i) % 3];
    const int edits = 1 + static_cast<int>(rng() % 4);
    for (int e = 0; e < edits; ++e) {
      const std::size_t at = rng() % text.size();
      switch (rng() % 3) {
        case 0: text[at] = static_cast<char>(rng() % 256); break;
        case 1: text.erase(at, 1 + rng() % 3); break;
        default: text.insert(at, 1, "{}[]\":,0e-tn"[rng() % 12]); break;
      }
      if (text.empty()) text = "{";
    }
    refused += parse_viewer_command(text) ? 0 : 1;
  }
  EXPECT_GT(refused, 15'000) << "most mutations break the command";
}

}  // namespace
