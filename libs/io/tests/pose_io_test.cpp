// SPDX-License-Identifier: BSD-3-Clause
// File sniffing (detect_kind, output_kind) and the pose readers (load_poses, read_rigid_file,
// read_tip) on files written here.
#include "ignav/io/pose_io.hpp"

#include <gtest/gtest.h>

#include "ignav/core/rigid.hpp"
#include "ignav/io/file_kind.hpp"
#include "ignav/io/sequence_io.hpp"
#include "temp_dir.hpp"

namespace ignav::io {
namespace {

using testing::TempDir;
using testing::write_text;

Rigid3 pose(double angle_rad, const Eigen::Vector3d& t) {
  Rigid3 T = Rigid3::Identity();
  T.linear() = so3_exp(Eigen::Vector3d(0, 0, angle_rad));
  T.translation() = t;
  return T;
}

TEST(FileKind, ContentDecidesWhereTheNameCannot) {
  TempDir dir;
  write_text(dir / "matrix.txt", "1 0 0 5\n0 1 0 0\n0 0 1 0\n0 0 0 1\n");
  write_text(dir / "points.txt", "3\n1 2 3\n4 5 6\n7 8 9\n");
  write_text(dir / "camera.json", R"({"camera_matrix": {}})");
  write_text(dir / "tools.json", R"({"tools": [{"markers": []}]})");
  write_text(dir / "plan.mrk.json", R"({"markups": []})");
  write_text(dir / "scan.what", "?");
  EXPECT_EQ(*detect_kind(dir / "matrix.txt"), FileKind::transforms);
  EXPECT_EQ(*detect_kind(dir / "points.txt"), FileKind::points);
  EXPECT_EQ(*detect_kind(dir / "camera.json"), FileKind::camera);
  EXPECT_EQ(*detect_kind(dir / "tools.json"), FileKind::tools);
  EXPECT_EQ(*detect_kind(dir / "plan.mrk.json"), FileKind::points);
  EXPECT_EQ(detect_kind(dir / "missing.txt").error().code, Errc::not_found);
  EXPECT_EQ(detect_kind(dir / "scan.what").error().code, Errc::invalid_argument);
  // A folder of matrices holds transforms; a recording is told from a volume by its frame fields.
  std::filesystem::create_directories(dir / "poses");
  write_text(dir / "poses" / "0.txt", "1 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 1\n");
  EXPECT_EQ(*detect_kind(dir / "poses"), FileKind::transforms);
  Sequence recording;
  recording.frames.push_back(SequenceFrame{0.0, {{"StylusToTracker", {}}}, {}});
  ASSERT_TRUE(write_sequence(dir / "take.mha", recording));
  EXPECT_EQ(*detect_kind(dir / "take.mha"), FileKind::recording);
  EXPECT_EQ(to_string(FileKind::recording), "recording");
  // What a name to be written asks for.
  EXPECT_EQ(output_kind("out.mha", FileKind::recording), FileKind::recording);
  EXPECT_EQ(output_kind("out.mha", FileKind::volume), FileKind::volume);
  EXPECT_EQ(output_kind("out.json", FileKind::camera), FileKind::camera);
  EXPECT_EQ(output_kind("out.json", FileKind::transforms), FileKind::transforms);
  EXPECT_EQ(output_kind("out.txt", FileKind::points), FileKind::points);
  EXPECT_FALSE(output_kind("out.what", FileKind::mesh));
}

TEST(LoadPoses, FollowsTheFrameGraphAndSkipsFramesWithoutIt) {
  TempDir dir;
  Sequence recording;
  std::vector<Rigid3> expected;
  for (int f = 0; f < 5; ++f) {
    const Rigid3 T_tracker_stylus = pose(0.1 * f, Eigen::Vector3d(f, 2, 300));
    const Rigid3 T_tracker_reference = pose(-0.2, Eigen::Vector3d(50, -10, 320 + f));
    SequenceFrame frame{0.1 * f, {}, {}};
    frame.transforms["StylusToTracker"] = {T_tracker_stylus.matrix(), ToolStatus::ok};
    // The reference is hidden in frame 2: StylusToReference cannot be made there.
    frame.transforms["ReferenceToTracker"] = {T_tracker_reference.matrix(), f == 2 ? ToolStatus::missing : ToolStatus::ok};
    recording.frames.push_back(frame);
    if (f != 2) expected.push_back(T_tracker_reference.inverse() * T_tracker_stylus);
  }
  ASSERT_TRUE(write_sequence(dir / "take.igs.mha", recording));
  const auto loaded = load_poses(dir / "take.igs.mha", "StylusToReference", "--transform");
  ASSERT_TRUE(loaded) << loaded.error().message;
  ASSERT_EQ(loaded->poses.size(), expected.size());
  EXPECT_EQ(loaded->skipped, 1U);
  for (std::size_t i = 0; i < expected.size(); ++i) EXPECT_LT(translation_distance_mm(loaded->poses[i], expected[i]), 1e-4);
  EXPECT_DOUBLE_EQ(loaded->timestamps_s[2], 0.3);
  // Two transforms recorded and none named: the error lists them.
  const auto unnamed = load_poses(dir / "take.igs.mha", "", "--transform");
  ASSERT_FALSE(unnamed);
  EXPECT_NE(unnamed.error().message.find("ReferenceToTracker, StylusToTracker"), std::string::npos) << unnamed.error().message;
  EXPECT_NE(unnamed.error().message.find("say which with --transform"), std::string::npos) << unnamed.error().message;
  EXPECT_FALSE(load_poses(dir / "take.igs.mha", "stylus", "--transform"));  // not a wire name
  EXPECT_EQ(load_poses(dir / "take.igs.mha", "PointerToReference", "--transform").error().code, Errc::not_found);
}

TEST(PoseFiles, OneRigidTransformAndATip) {
  TempDir dir;
  write_text(dir / "T.txt", "0 -1 0 10\n1 0 0 20\n0 0 1 30\n0 0 0 1\n");
  write_text(dir / "two.txt", "1 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 1\n1 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 1\n");
  write_text(dir / "scaled.txt", "2 0 0 0\n0 2 0 0\n0 0 2 0\n0 0 0 1\n");
  const auto T = read_rigid_file(dir / "T.txt", "--initial");
  ASSERT_TRUE(T);
  EXPECT_TRUE(T->translation().isApprox(Eigen::Vector3d(10, 20, 30)));
  EXPECT_NE(read_rigid_file(dir / "two.txt", "--initial").error().message.find("--initial"), std::string::npos);
  EXPECT_NE(read_rigid_file(dir / "two.txt", "--initial").error().message.find("2 matrices"), std::string::npos);
  EXPECT_FALSE(read_rigid_file(dir / "scaled.txt", "--initial"));
  // The tip: from the matrix's translation, or from pivot calibration's JSON.
  EXPECT_TRUE(read_tip(dir / "T.txt")->isApprox(Eigen::Vector3d(10, 20, 30)));
  write_text(dir / "tip.json", R"({"p_tool_tip_mm": [1.5, -2, 160]})");
  write_text(dir / "bad_tip.json", R"({"p_tool_tip_mm": [1.5, "x", 160]})");
  write_text(dir / "not.json", "{");
  EXPECT_TRUE(read_tip(dir / "tip.json")->isApprox(Eigen::Vector3d(1.5, -2, 160)));
  EXPECT_NE(read_tip(dir / "bad_tip.json").error().message.find("p_tool_tip_mm"), std::string::npos);
  EXPECT_EQ(read_tip(dir / "not.json").error().code, Errc::invalid_argument);
  EXPECT_EQ(read_tip(dir / "none.json").error().code, Errc::not_found);
}

}  // namespace
}  // namespace ignav::io
