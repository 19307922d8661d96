// SPDX-License-Identifier: BSD-3-Clause
// Interoperability with the reference library (Debian libopenigtlink-dev 1.11, header version 1):
// what it packs we decode, and what we encode it unpacks with its CRC check on.
#include <cstring>

#include <gtest/gtest.h>
#include <igtlImageMessage.h>
#include <igtlMessageHeader.h>
#include <igtlStatusMessage.h>
#include <igtlStringMessage.h>
#include <igtlTrackingDataMessage.h>
#include <igtlTransformMessage.h>

#include "ignav/streaming/igtl.hpp"

namespace ignav::streaming::igtl {
namespace {

Bytes packed(::igtl::MessageBase* m) {
  m->Pack();
  const auto* p = static_cast<const std::uint8_t*>(m->GetPackPointer());
  return Bytes(p, p + m->GetPackSize());
}

/// Our bytes into a reference message object; true when it unpacked the body with a good CRC.
template <class M>
bool unpack_into(const Bytes& bytes, typename M::Pointer& out) {
  auto header = ::igtl::MessageHeader::New();
  header->InitPack();
  std::memcpy(header->GetPackPointer(), bytes.data(), kHeaderSize);
  header->Unpack();
  out = M::New();
  out->SetMessageHeader(header);
  out->AllocatePack();
  if (static_cast<std::size_t>(out->GetPackBodySize()) != bytes.size() - kHeaderSize) return false;
  std::memcpy(out->GetPackBodyPointer(), bytes.data() + kHeaderSize, bytes.size() - kHeaderSize);
  return (out->Unpack(1) & ::igtl::MessageHeader::UNPACK_BODY) != 0;
}

Eigen::Matrix4d sample_pose() {
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T.topLeftCorner<3, 3>() = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, -2, 0.5).normalized()).toRotationMatrix();
  T.topRightCorner<3, 1>() = Eigen::Vector3d(12.5, -40.25, 101.0);
  return T;
}

TEST(IgtlInterop, TransformBothWays) {
  const Eigen::Matrix4d T = sample_pose();
  // Theirs to ours.
  auto theirs = ::igtl::TransformMessage::New();
  theirs->SetDeviceName("StylusTipToReference");
  ::igtl::Matrix4x4 m;
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) m[r][c] = static_cast<float>(T(r, c));
  }
  theirs->SetMatrix(m);
  auto stamp = ::igtl::TimeStamp::New();
  stamp->SetTime(1765756800u, 250000000u);
  theirs->SetTimeStamp(stamp);
  const auto decoded = decode_message(packed(theirs));
  ASSERT_TRUE(decoded) << decoded.error().message;
  EXPECT_EQ(decoded->header.type, "TRANSFORM");
  EXPECT_EQ(decoded->header.device_name, "StylusTipToReference");
  EXPECT_NEAR(from_wire_timestamp(decoded->header.timestamp), 1765756800.25, 1e-6);
  const auto ours_T = decode_transform(decoded->content);
  ASSERT_TRUE(ours_T);
  EXPECT_LT((*ours_T - T).cwiseAbs().maxCoeff(), 1e-5);
  // Ours to theirs.
  Message ours;
  ours.header.type = "TRANSFORM";
  ours.header.device_name = "ReferenceToTracker";
  ours.header.timestamp = to_wire_timestamp(1765756801.5);
  ours.content = encode_transform(T);
  ::igtl::TransformMessage::Pointer back;
  ASSERT_TRUE(unpack_into<::igtl::TransformMessage>(*encode_message(ours), back));
  EXPECT_STREQ(back->GetDeviceName(), "ReferenceToTracker");
  ::igtl::Matrix4x4 got;
  back->GetMatrix(got);
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 4; ++c) EXPECT_NEAR(got[r][c], T(r, c), 1e-5);
  }
}

TEST(IgtlInterop, StringStatusBothWays) {
  auto s = ::igtl::StringMessage::New();
  s->SetDeviceName("Note");
  s->SetString("registration accepted");
  const auto ds = decode_message(packed(s));
  ASSERT_TRUE(ds);
  EXPECT_EQ(decode_string(ds->content)->value, "registration accepted");
  Message ours;
  ours.header.type = "STRING";
  ours.header.device_name = "Note";
  ours.content = *encode_string({3, "tool not visible"});
  ::igtl::StringMessage::Pointer back;
  ASSERT_TRUE(unpack_into<::igtl::StringMessage>(*encode_message(ours), back));
  EXPECT_STREQ(back->GetString(), "tool not visible");

  Message status;
  status.header.type = "STATUS";
  status.header.device_name = "Tracker";
  status.content = *encode_status({Status::not_ready, 3, "NOT_VISIBLE", "Stylus out of view"});
  ::igtl::StatusMessage::Pointer st;
  ASSERT_TRUE(unpack_into<::igtl::StatusMessage>(*encode_message(status), st));
  EXPECT_EQ(st->GetCode(), Status::not_ready);
  EXPECT_STREQ(st->GetErrorName(), "NOT_VISIBLE");
  EXPECT_STREQ(st->GetStatusString(), "Stylus out of view");
}

TEST(IgtlInterop, TrackingDataBothWays) {
  const Eigen::Matrix4d T = sample_pose();
  std::vector<TrackingElement> elements{{"Stylus", 2, T}, {"Reference", 2, Eigen::Matrix4d::Identity()}};
  Message ours;
  ours.header.type = "TDATA";
  ours.header.device_name = "Tracker";
  ours.content = *encode_tdata(elements);
  ::igtl::TrackingDataMessage::Pointer back;
  ASSERT_TRUE(unpack_into<::igtl::TrackingDataMessage>(*encode_message(ours), back));
  ASSERT_EQ(back->GetNumberOfTrackingDataElements(), 2);
  ::igtl::TrackingDataElement::Pointer e;
  back->GetTrackingDataElement(0, e);
  EXPECT_STREQ(e->GetName(), "Stylus");
  ::igtl::Matrix4x4 got;
  e->GetMatrix(got);
  EXPECT_NEAR(got[1][3], T(1, 3), 1e-4);
  // And theirs back through ours.
  const auto decoded = decode_message(packed(back));
  ASSERT_TRUE(decoded);
  const auto els = decode_tdata(decoded->content);
  ASSERT_TRUE(els);
  ASSERT_EQ(els->size(), 2u);
  EXPECT_EQ((*els)[1].name, "Reference");
  EXPECT_LT(((*els)[0].matrix - T).cwiseAbs().maxCoeff(), 1e-4);
}

TEST(IgtlInterop, ImageBothWays) {
  Image im;
  im.scalar_type = 5;  // uint16
  im.endian = 2;
  im.coordinate = 2;   // LPS
  im.size = {4, 3, 2};
  im.subvolume_size = im.size;
  im.matrix = Eigen::Matrix4d::Identity();
  im.matrix.topLeftCorner<3, 3>() = Eigen::Vector3d(0.5, 0.5, 2.0).asDiagonal();
  im.matrix.topRightCorner<3, 1>() = Eigen::Vector3d(10, 20, 30);
  for (int k = 0; k < 24; ++k) {
    im.voxels.push_back(static_cast<std::uint8_t>(k));  // little-endian uint16 k
    im.voxels.push_back(0);
  }
  Message ours;
  ours.header.type = "IMAGE";
  ours.header.device_name = "CT";
  ours.content = *encode_image(im);
  ::igtl::ImageMessage::Pointer back;
  ASSERT_TRUE(unpack_into<::igtl::ImageMessage>(*encode_message(ours), back));
  int size[3];
  back->GetDimensions(size);
  EXPECT_EQ(size[0], 4);
  EXPECT_EQ(size[2], 2);
  float spacing[3];
  back->GetSpacing(spacing);
  EXPECT_NEAR(spacing[2], 2.0, 1e-6);
  EXPECT_EQ(back->GetScalarType(), 5);
  EXPECT_EQ(static_cast<const std::uint8_t*>(back->GetScalarPointer())[10], 5);
  const auto decoded = decode_message(packed(back));
  ASSERT_TRUE(decoded) << decoded.error().message;
  const auto again = decode_image(decoded->content);
  ASSERT_TRUE(again) << again.error().message;
  EXPECT_EQ(again->voxels, im.voxels);
  EXPECT_LT((again->matrix - im.matrix).cwiseAbs().maxCoeff(), 1e-5);
}

}  // namespace
}  // namespace ignav::streaming::igtl
