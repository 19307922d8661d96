// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/io/sequence_io.hpp"

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <thread>

#include <gtest/gtest.h>

#include "ignav/core/rigid.hpp"
#include "temp_dir.hpp"

namespace ignav::io {
namespace {

SequenceFrame frame_at(std::size_t i) {
  SequenceFrame f;
  f.timestamp_s = 12.5 + 0.02 * static_cast<double>(i);
  Rigid3 T = Rigid3::Identity();
  T.linear() = so3_exp(Eigen::Vector3d(0.01 * static_cast<double>(i), 0.2, -0.1));
  T.translation() = Eigen::Vector3d(10.0 + static_cast<double>(i), -20.5, 1500.25);
  f.transforms["StylusToTracker"] = SequenceTransform{T.matrix(), ToolStatus::ok};
  f.transforms["ReferenceToTracker"] =
      SequenceTransform{Eigen::Matrix4d::Identity(), i % 3 == 0 ? ToolStatus::missing : ToolStatus::ok};
  f.fields["FrameNumber"] = std::to_string(i);
  return f;
}

Sequence sample(std::size_t n, bool images) {
  Sequence s;
  for (std::size_t i = 0; i < n; ++i) s.frames.push_back(frame_at(i));
  if (images) {
    s.images.width = 4;
    s.images.height = 3;
    s.images.type = ScalarType::uint16;
    for (std::size_t i = 0; i < 4 * 3 * n * 2; ++i) s.images.pixels.push_back(static_cast<std::uint8_t>(i * 7));
  }
  return s;
}

void expect_same(const Sequence& a, const Sequence& b) {
  ASSERT_EQ(a.frames.size(), b.frames.size());
  for (std::size_t i = 0; i < a.frames.size(); ++i) {
    EXPECT_EQ(a.frames[i].timestamp_s, b.frames[i].timestamp_s);
    ASSERT_EQ(a.frames[i].transforms.size(), b.frames[i].transforms.size());
    for (const auto& [name, t] : a.frames[i].transforms) {
      const auto it = b.frames[i].transforms.find(name);
      ASSERT_NE(it, b.frames[i].transforms.end()) << name;
      EXPECT_EQ(it->second.T, t.T) << "frame " << i << " " << name;
      EXPECT_EQ(it->second.status, t.status);
    }
    EXPECT_EQ(a.frames[i].fields.at("FrameNumber"), b.frames[i].fields.at("FrameNumber"));
  }
  EXPECT_EQ(a.images.width, b.images.width);
  EXPECT_EQ(a.images.pixels, b.images.pixels);
}

class SequenceRoundTrip : public ::testing::TestWithParam<std::tuple<std::string, bool>> {};

TEST_P(SequenceRoundTrip, KeepsTransformsStatusesTimestampsAndImages) {
  const auto& [extension, images] = GetParam();
  testing::TempDir dir;
  const Sequence s = sample(25, images);
  ASSERT_TRUE(write_sequence(dir / ("rec" + extension), s));
  const auto back = read_sequence(dir / ("rec" + extension));
  ASSERT_TRUE(back) << back.error().message;
  EXPECT_TRUE(back->complete);
  expect_same(s, *back);
  EXPECT_EQ(back->transform_names(), (std::vector<std::string>{"ReferenceToTracker", "StylusToTracker"}));
}

INSTANTIATE_TEST_SUITE_P(Formats, SequenceRoundTrip,
                         ::testing::Combine(::testing::Values(".igs.mha", ".mha", ".seq.nrrd"), ::testing::Bool()));

TEST(SequenceFile, WrittenFileLooksLikePlus) {
  testing::TempDir dir;
  ASSERT_TRUE(write_sequence(dir / "rec.igs.mha", sample(2, false)));
  const std::string text = testing::read_text(dir / "rec.igs.mha");
  EXPECT_TRUE(text.starts_with("ObjectType = Image\nNDims = 3\n"));
  EXPECT_NE(text.find("DimSize = 0 0 2\n"), std::string::npos);
  EXPECT_NE(text.find("Seq_Frame0001_StylusToTrackerTransform = "), std::string::npos);
  EXPECT_NE(text.find("Seq_Frame0000_ReferenceToTrackerTransformStatus = MISSING\n"), std::string::npos);
  EXPECT_NE(text.find("Seq_Frame0001_Timestamp = 12.52\n"), std::string::npos);
  EXPECT_TRUE(text.ends_with("ElementDataFile = LOCAL\n"));
}

TEST(SequenceFile, ReadsAHandWrittenPlusFile) {
  testing::TempDir dir;
  testing::write_text(dir / "plus.igs.mha",
                      "ObjectType = Image\nNDims = 3\nBinaryData = True\nDimSize = 0 0 2\nElementType = MET_UCHAR\n"
                      "Seq_Frame0000_ProbeToTrackerTransform = 1 0 0 1 0 1 0 2 0 0 1 3 0 0 0 1\n"
                      "Seq_Frame0000_ProbeToTrackerTransformStatus = OK\nSeq_Frame0000_Timestamp = 0.5\n"
                      "Seq_Frame0001_ProbeToTrackerTransform = 1 0 0 4 0 1 0 5 0 0 1 6 0 0 0 1\n"
                      "Seq_Frame0001_ProbeToTrackerTransformStatus = OUT_OF_VIEW\nSeq_Frame0001_Timestamp = 0.6\n"
                      "ElementDataFile = LOCAL\n");
  const auto s = read_sequence(dir / "plus.igs.mha");
  ASSERT_TRUE(s) << s.error().message;
  ASSERT_EQ(s->frames.size(), 2u);
  EXPECT_EQ(s->frames[1].transforms.at("ProbeToTracker").T(1, 3), 5.0);
  EXPECT_EQ(s->frames[1].transforms.at("ProbeToTracker").status, ToolStatus::out_of_view);
}

TEST(SequenceWriter, StreamsAndClosesIntoACompleteFile) {
  testing::TempDir dir;
  auto writer = SequenceWriter::open(dir / "stream.igs.mha");
  ASSERT_TRUE(writer) << writer.error().message;
  const Sequence s = sample(40, false);
  for (const auto& f : s.frames) ASSERT_TRUE(writer->append(f));
  // Before close: the file already reads back, marked incomplete.
  const auto partial = read_sequence(dir / "stream.igs.mha");
  ASSERT_TRUE(partial) << partial.error().message;
  EXPECT_FALSE(partial->complete);
  EXPECT_EQ(partial->frames.size(), 40u);
  ASSERT_TRUE(writer->close());
  const auto done = read_sequence(dir / "stream.igs.mha");
  ASSERT_TRUE(done) << done.error().message;
  EXPECT_TRUE(done->complete);
  expect_same(s, *done);
  EXPECT_FALSE(writer->append(s.frames[0]));  // closed
}

TEST(SequenceWriter, AProcessKilledMidRecordingLeavesEveryFlushedFrame) {
  testing::TempDir dir;
  const auto path = dir / "killed.igs.mha";
  const auto progress = dir / "progress";
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    // The child records forever, noting after each flushed append how many frames it has written.
    auto writer = SequenceWriter::open(path);
    if (!writer) _exit(3);
    for (std::size_t i = 0;; ++i) {
      if (!writer->append(frame_at(i))) _exit(4);
      testing::write_text(progress, std::to_string(i + 1));
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
  }
  std::size_t flushed = 0;
  for (int wait = 0; wait < 5000 && flushed < 50; ++wait) {
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
    const std::string text = testing::read_text(progress);
    if (!text.empty()) flushed = std::stoul(text);
  }
  ASSERT_EQ(kill(child, SIGKILL), 0);
  int status = 0;
  ASSERT_EQ(waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFSIGNALED(status)) << "the recorder must have been killed, not have exited";
  // The progress file may lag the recording by at most one frame (killed between the two writes).
  const std::size_t at_least = std::stoul(testing::read_text(progress));
  ASSERT_GE(at_least, 50u);

  const auto s = read_sequence(path);
  ASSERT_TRUE(s) << s.error().message;
  EXPECT_FALSE(s->complete);
  ASSERT_GE(s->frames.size(), at_least);
  EXPECT_LE(s->frames.size(), at_least + 1);
  for (std::size_t i = 0; i < s->frames.size(); ++i) {
    const SequenceFrame expected = frame_at(i);
    EXPECT_EQ(s->frames[i].timestamp_s, expected.timestamp_s);
    EXPECT_EQ(s->frames[i].transforms.at("StylusToTracker").T, expected.transforms.at("StylusToTracker").T);
  }
}

TEST(SequenceWriter, CutMidFrameKeepsOnlyCompleteFrames) {
  testing::TempDir dir;
  {
    auto writer = SequenceWriter::open(dir / "cut.igs.mha");
    ASSERT_TRUE(writer);
    for (std::size_t i = 0; i < 10; ++i) ASSERT_TRUE(writer->append(frame_at(i)));
  }  // the destructor closes
  // Simulate a crash in the middle of frame 9's lines: drop the end marker and half of frame 9.
  std::string text = testing::read_text(dir / "cut.igs.mha");
  const auto frame9 = text.find("Seq_Frame0009_");
  ASSERT_NE(frame9, std::string::npos);
  text.resize(frame9 + 60);
  testing::write_text(dir / "cut.igs.mha", text);
  const auto s = read_sequence(dir / "cut.igs.mha");
  ASSERT_TRUE(s) << s.error().message;
  EXPECT_FALSE(s->complete);
  EXPECT_EQ(s->frames.size(), 9u);
}

TEST(SequenceFile, RefusesCorruptInput) {
  testing::TempDir dir;
  ASSERT_TRUE(write_sequence(dir / "img.igs.mha", sample(5, true)));
  testing::truncate_to(dir / "img.igs.mha", 0.97);
  const auto truncated = read_sequence(dir / "img.igs.mha");
  ASSERT_FALSE(truncated);
  EXPECT_EQ(truncated.error().code, Errc::io);
  EXPECT_NE(truncated.error().message.find("truncated"), std::string::npos) << truncated.error().message;

  ASSERT_TRUE(write_sequence(dir / "img.seq.nrrd", sample(5, true)));
  testing::truncate_to(dir / "img.seq.nrrd", 0.97);
  EXPECT_EQ(read_sequence(dir / "img.seq.nrrd").error().code, Errc::io);

  testing::write_text(dir / "magic.seq.nrrd", "NOTNRRD\n");
  EXPECT_EQ(read_sequence(dir / "magic.seq.nrrd").error().code, Errc::io);
  testing::write_text(dir / "magic.igs.mha", "Hello = World\n");
  EXPECT_EQ(read_sequence(dir / "magic.igs.mha").error().code, Errc::io);

  const std::string head = "ObjectType = Image\nNDims = 3\nDimSize = 0 0 1\nElementType = MET_UCHAR\n";
  testing::write_text(dir / "nan.igs.mha", head + "Seq_Frame0000_AToBTransform = 1 0 0 nan 0 1 0 0 0 0 1 0 0 0 0 1\n"
                                                  "Seq_Frame0000_Timestamp = 1\nElementDataFile = LOCAL\n");
  const auto nan = read_sequence(dir / "nan.igs.mha");
  ASSERT_FALSE(nan);
  EXPECT_NE(nan.error().message.find("frame 0 AToBTransform"), std::string::npos) << nan.error().message;
  testing::write_text(dir / "short.igs.mha", head + "Seq_Frame0000_AToBTransform = 1 0 0 0 0 1 0 0 0 0 1 0\n"
                                                    "Seq_Frame0000_Timestamp = 1\nElementDataFile = LOCAL\n");
  EXPECT_NE(read_sequence(dir / "short.igs.mha").error().message.find("12 numbers, expected 16"), std::string::npos);
  testing::write_text(dir / "count.igs.mha", head + "Seq_Frame0000_Timestamp = 1\nSeq_Frame0001_Timestamp = 2\n"
                                                    "ElementDataFile = LOCAL\n");
  EXPECT_NE(read_sequence(dir / "count.igs.mha").error().message.find("declares 1 frames but 2"), std::string::npos);
  testing::write_text(dir / "nostamp.igs.mha", head + "Seq_Frame0000_AToBTransformStatus = OK\nElementDataFile = LOCAL\n");
  EXPECT_NE(read_sequence(dir / "nostamp.igs.mha").error().message.find("no Timestamp"), std::string::npos);
  testing::write_text(dir / "status.igs.mha", head + "Seq_Frame0000_AToBTransformStatus = FINE\nSeq_Frame0000_Timestamp = 1\n"
                                                     "ElementDataFile = LOCAL\n");
  EXPECT_FALSE(read_sequence(dir / "status.igs.mha"));
  EXPECT_EQ(read_sequence(dir / "x.csv").error().code, Errc::invalid_argument);
}

TEST(SequenceFile, TrackingFramesBecomeWireNamedTransforms) {
  TrackingFrame frame;
  frame.tracker = FrameId{"Tracker"};
  ToolPose stylus{FrameId{"Stylus"}, Rigid3::Identity(), ToolStatus::ok, 0.1};
  stylus.T_tracker_tool.translation() = Eigen::Vector3d(1, 2, 3);
  frame.tools = {stylus, ToolPose{FrameId{"Reference"}, Rigid3::Identity(), ToolStatus::out_of_view, 0}};
  const SequenceFrame f = to_sequence_frame(frame, 3.25);
  EXPECT_EQ(f.timestamp_s, 3.25);
  EXPECT_EQ(f.transforms.at("StylusToTracker").T(2, 3), 3.0);
  EXPECT_EQ(f.transforms.at("ReferenceToTracker").status, ToolStatus::out_of_view);
}

}  // namespace
}  // namespace ignav::io

namespace ignav::io {
namespace {

TEST(SequenceIo, RefusesAnEmptyFileAndAMatrixThatIsNotAffine) {
  testing::TempDir dir;
  testing::write_text(dir / "empty.igs.mha", "");
  const auto empty = read_sequence(dir / "empty.igs.mha");
  ASSERT_FALSE(empty) << "a 0-byte recording read as " << empty->frames.size() << " frames";
  EXPECT_NE(empty.error().message.find("empty"), std::string::npos) << empty.error().message;
  const std::string head =
      "ObjectType = Image\nNDims = 3\nDimSize = 0 0 1\nElementType = MET_UCHAR\n"
      "Seq_Frame0000_StylusToTrackerTransform = 1 0 0 10 0 1 0 20 0 0 1 30 ";
  testing::write_text(dir / "row.igs.mha", head + "0 0 0.5 1\nSeq_Frame0000_Timestamp = 0.5\nElementDataFile = LOCAL\n");
  const auto row = read_sequence(dir / "row.igs.mha");
  ASSERT_FALSE(row);
  EXPECT_NE(row.error().message.find("the last row is 0 0 0.5 1, expected 0 0 0 1"), std::string::npos) << row.error().message;
  testing::write_text(dir / "ok.igs.mha", head + "0 0 0 1\nSeq_Frame0000_Timestamp = 0.5\nElementDataFile = LOCAL\n");
  const auto ok = read_sequence(dir / "ok.igs.mha");
  ASSERT_TRUE(ok) << ok.error().message;
  EXPECT_EQ(ok->frames.size(), 1u);
}

}  // namespace
}  // namespace ignav::io

namespace ignav::io {
namespace {

const std::filesystem::path kPlusSequences = std::filesystem::path(IGNAV_TEST_DATA_SOURCE) / "plus_sequences";

// A tracking-only recording in PLUS's own layout (MET_OTHER, DimSize 0 0 N, XX ultrasound fields,
// ImageStatus INVALID per frame) was refused: "ElementType 'MET_OTHER' is not supported".
TEST(SequenceFile, ReadsPlusTrackerOnlyAndCompressedImageLayouts) {
  const auto tracker = read_sequence(kPlusSequences / "tracker_only.seq.mha");
  ASSERT_TRUE(tracker) << tracker.error().message;
  ASSERT_EQ(tracker->frames.size(), 3u);
  EXPECT_EQ(tracker->images.width * tracker->images.height, 0u);
  EXPECT_EQ(tracker->header.at("UltrasoundImageOrientation"), "XX");
  const auto& f1 = tracker->frames[1];
  EXPECT_EQ(f1.transforms.at("StylusToTracker").status, ToolStatus::invalid);
  EXPECT_EQ(tracker->frames[2].transforms.at("StylusToTracker").T(0, 3), 12.0);
  EXPECT_EQ(tracker->frames[0].transforms.at("ReferenceToTracker").T(2, 3), -1510.0);
  EXPECT_DOUBLE_EQ(tracker->frames[2].timestamp_s, 3.6);
  EXPECT_EQ(f1.fields.at("FrameNumber"), "101");
  EXPECT_EQ(f1.fields.at("UnfilteredTimestamp"), "3.548000");
  EXPECT_FALSE(f1.fields.contains("ImageStatus")) << "the no-image mark is layout, not data";

  const auto images = read_sequence(kPlusSequences / "images_compressed.igs.mha");
  ASSERT_TRUE(images) << images.error().message;
  EXPECT_EQ(images->images.width, 4u);
  EXPECT_EQ(images->images.height, 3u);
  ASSERT_EQ(images->images.pixels.size(), 36u);
  for (std::size_t i = 0; i < 36; ++i) EXPECT_EQ(images->images.pixels[i], static_cast<std::uint8_t>((7 * i) % 256)) << i;
  EXPECT_EQ(images->frames[0].fields.at("ImageStatus"), "OK");

  // The NRRD form in its smallest layout (no type, encoding or data; space dimension 2).
  const auto nrrd = read_sequence(kPlusSequences / "tracker_only_minimal.igs.nrrd");
  ASSERT_TRUE(nrrd) << nrrd.error().message;
  ASSERT_EQ(nrrd->frames.size(), 3u);
  EXPECT_EQ(nrrd->images.width * nrrd->images.height, 0u);
  EXPECT_DOUBLE_EQ(nrrd->frames[1].timestamp_s, 1.55);
  EXPECT_EQ(nrrd->frames[1].transforms.at("StylusToReference").T(2, 3), 3.25);
  EXPECT_EQ(nrrd->frames[1].transforms.at("StylusToReference").status, ToolStatus::ok);
  EXPECT_EQ(nrrd->frames[2].transforms.at("StylusToReference").status, ToolStatus::invalid);

  // MET_OTHER names no pixel type: with images it is refused.
  testing::TempDir dir;
  std::string text = testing::read_text(kPlusSequences / "tracker_only.seq.mha");
  text.replace(text.find("DimSize = 0 0 3"), 15, "DimSize = 2 2 3");
  testing::write_text(dir / "odd.seq.mha", text);
  const auto odd = read_sequence(dir / "odd.seq.mha");
  ASSERT_FALSE(odd);
  EXPECT_NE(odd.error().message.find("MET_OTHER"), std::string::npos) << odd.error().message;
}

// What ignav writes without images is PLUS's layout, whole file or frame by frame, and reads back.
TEST(SequenceFile, WritesTrackerOnlyFilesAsPlusDoes) {
  testing::TempDir dir;
  const Sequence s = sample(3, false);
  ASSERT_TRUE(write_sequence(dir / "rec.seq.mha", s));
  auto writer = SequenceWriter::open(dir / "live.igs.mha");
  ASSERT_TRUE(writer) << writer.error().message;
  for (const auto& f : s.frames) ASSERT_TRUE(writer->append(f));
  ASSERT_TRUE(writer->close());
  for (const char* name : {"rec.seq.mha", "live.igs.mha"}) {
    const std::string text = testing::read_text(dir / name);
    for (const char* line : {"ElementType = MET_OTHER\n", "Kinds = domain domain list\n", "UltrasoundImageOrientation = XX\n",
                             "UltrasoundImageType = XX\n", "Seq_Frame0002_ImageStatus = INVALID\n", "DimSize = 0 0 3"})
      EXPECT_NE(text.find(line), std::string::npos) << name << " lacks " << line;
    const auto back = read_sequence(dir / name);
    ASSERT_TRUE(back) << name << ": " << back.error().message;
    expect_same(s, *back);
    EXPECT_EQ(back->frames[0].fields.size(), 1u) << "only FrameNumber comes back";
  }
  // With images the pixel type is written, and no XX.
  ASSERT_TRUE(write_sequence(dir / "img.igs.mha", sample(2, true)));
  const std::string with_images = testing::read_text(dir / "img.igs.mha");
  EXPECT_NE(with_images.find("ElementType = MET_USHORT\n"), std::string::npos);
  EXPECT_EQ(with_images.find("= XX"), std::string::npos);
}

}  // namespace
}  // namespace ignav::io
