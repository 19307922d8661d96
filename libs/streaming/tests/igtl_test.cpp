// SPDX-License-Identifier: BSD-3-Clause
// The OpenIGTLink codec against the reference implementation's own test messages
// (tests/data/openigtlink/EXPECTED.md): each decodes to the values packed into it and encodes back
// to the same bytes. Then malformed input: every kind is refused with Errc::protocol, never a crash.
#include "ignav/streaming/igtl.hpp"

#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>

#include <gtest/gtest.h>

namespace ignav::streaming::igtl {
namespace {

const std::filesystem::path kDir = std::filesystem::path(IGNAV_TEST_DATA_SOURCE) / "openigtlink";

Bytes read(const std::string& name) {
  std::ifstream in(kDir / name, std::ios::binary);
  EXPECT_TRUE(in) << name;
  return Bytes(std::istreambuf_iterator<char>(in), {});
}

/// Decodes, checks the round trip to identical bytes, and returns the message.
Message golden(const std::string& name) {
  const Bytes bytes = read(name);
  auto m = decode_message(bytes);
  EXPECT_TRUE(m) << name << ": " << (m ? "" : m.error().message);
  if (!m) return {};
  auto again = encode_message(*m);
  EXPECT_TRUE(again) << name;
  if (again) {
    EXPECT_EQ(*again, bytes) << name << ": re-encoding changed the bytes";
  }
  return *m;
}

void expect_reference_transform(const Eigen::Matrix4d& T) {
  Eigen::Matrix4d expected;
  expected << -0.954892, -0.196632, 0.222525, 46.0531, 0.196632, 0.142857, 0.970014, 19.4709, -0.222525, 0.970014, -0.0977491, 46.0531, 0, 0, 0, 1;
  EXPECT_LT((T - expected).cwiseAbs().maxCoeff(), 1e-5);
}

TEST(IgtlCrc, KnownAnswer) {
  const std::string check = "123456789";
  const ByteView bytes(reinterpret_cast<const std::uint8_t*>(check.data()), check.size());
  EXPECT_EQ(crc64(bytes), 0x6C40DF5F0B497347ull);  // CRC-64/ECMA-182's check value
  EXPECT_EQ(crc64(bytes.subspan(4), crc64(bytes.first(4))), crc64(bytes));  // chained
}

TEST(IgtlGolden, Transform) {
  const Message m = golden("transform__test_transform_message.bin");
  EXPECT_EQ(m.header.version, 1);
  EXPECT_EQ(m.header.type, "TRANSFORM");
  EXPECT_EQ(m.header.device_name, "DeviceName");
  EXPECT_EQ(m.header.timestamp, 0x00000000499602D4ull);
  const auto T = decode_transform(m.content);
  ASSERT_TRUE(T);
  expect_reference_transform(*T);
  EXPECT_EQ(encode_transform(*T), m.content);
}

TEST(IgtlGolden, Position) {
  const Message m = golden("position__test_position_message.bin");
  const auto p = decode_position(m.content);
  ASSERT_TRUE(p);
  EXPECT_NEAR(p->position.x(), 46.0531, 1e-4);
  EXPECT_NEAR(p->position.y(), 19.4709, 1e-4);
  EXPECT_NEAR(p->orientation.y(), 0.5773502691, 1e-6);
  EXPECT_NEAR(p->orientation.w(), 0.3333333333, 1e-6);
  EXPECT_EQ(encode_position(*p), m.content);
}

TEST(IgtlGolden, StringStatusCommand) {
  const auto s = decode_string(golden("string__test_string_message.bin").content);
  ASSERT_TRUE(s);
  EXPECT_EQ(s->encoding, 3);
  EXPECT_EQ(s->value, "Welcome to OpenIGTLink");
  const Message sm = golden("status__test_status_message.bin");
  const auto st = decode_status(sm.content);
  ASSERT_TRUE(st);
  EXPECT_EQ(st->code, Status::disabled);
  EXPECT_EQ(st->subcode, 10);
  EXPECT_EQ(st->error_name, "ACTUATOR_DISABLED");
  EXPECT_EQ(st->message, "Actuator A is disabled.");
  EXPECT_EQ(*encode_status(*st), sm.content);
  const Message cm = golden("command__test_command_message.bin");
  EXPECT_EQ(cm.header.device_name, "");
  const auto c = decode_command(cm.content);
  ASSERT_TRUE(c);
  EXPECT_EQ(c->id, 5u);
  EXPECT_EQ(c->name, "This is a test command");
  EXPECT_EQ(c->content, "Start the tracking machine");
  EXPECT_EQ(*encode_command(*c), cm.content);
}

/// Big-endian bytes of an unsigned value, `n` of them.
Bytes be(std::uint64_t v, int n) {
  Bytes out;
  for (int i = n - 1; i >= 0; --i) out.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
  return out;
}
void append(Bytes& to, const Bytes& more) { to.insert(to.end(), more.begin(), more.end()); }
void append(Bytes& to, const std::string& text, std::size_t padded_to = 0) {
  to.insert(to.end(), text.begin(), text.end());
  to.resize(to.size() + (padded_to > text.size() ? padded_to - text.size() : 0), 0);
}

// Our encoders against bytes laid out by hand from the specification (the reference library in
// Debian, 1.11, has no COMMAND messages): STRING is encoding u16, length u16, the text; COMMAND and
// RTS_COMMAND are id u32, name char[128] zero-padded, encoding u16, length u32, the text; all
// big-endian. A version-2 message adds the 12-byte extended header (its size 12, metadata header
// size, metadata size, message id), and after the content the metadata header (count; key size,
// encoding, value size per entry) and the keys and values; the header's CRC covers the whole body.
TEST(IgtlGolden, StringAndRtsCommandEncodeToTheSpecifiedBytes) {
  const Message reference = golden("string__test_string_message.bin");
  const auto welcome = decode_string(reference.content);
  ASSERT_TRUE(welcome);
  EXPECT_EQ(*encode_string(*welcome), reference.content) << "the reference library's own STRING content";

  const std::string utf8 = "Zielpunkt erreicht \xc3\xa4";  // UTF-8 (MIBenum 106), 21 bytes
  Bytes string_content = be(106, 2);
  append(string_content, be(utf8.size(), 2));
  append(string_content, utf8);
  EXPECT_EQ(*encode_string({106, utf8}), string_content);
  EXPECT_EQ(decode_string(string_content)->value, utf8);

  const Command reply{42, "ACK_StartTracking", 3, "<Command Status=\"SUCCESS\"/>"};
  Bytes command_content = be(42, 4);
  append(command_content, reply.name, 128);
  append(command_content, be(3, 2));
  append(command_content, be(reply.content.size(), 4));
  append(command_content, reply.content);
  ASSERT_EQ(command_content.size(), 4u + 128 + 2 + 4 + reply.content.size());
  EXPECT_EQ(*encode_command(reply), command_content);

  Message m;
  m.header.version = 2;
  m.header.type = "RTS_COMMAND";
  m.header.device_name = "ignav";
  m.header.timestamp = 0x00000000499602D4ull;
  m.message_id = 9;
  m.metadata = {{"Status", 3, "SUCCESS"}};
  m.content = command_content;
  Bytes body = be(12, 2);  // extended header: its size, metadata header size, metadata size, message id
  append(body, be(2 + 8, 2));
  append(body, be(6 + 7, 4));
  append(body, be(9, 4));
  append(body, command_content);
  append(body, be(1, 2));  // metadata header: the count, then per entry key size, encoding, value size
  append(body, be(6, 2));
  append(body, be(3, 2));
  append(body, be(7, 4));
  append(body, std::string("Status"));
  append(body, std::string("SUCCESS"));
  Bytes expected = be(2, 2);
  append(expected, std::string("RTS_COMMAND"), 12);
  append(expected, std::string("ignav"), 20);
  append(expected, be(0x00000000499602D4ull, 8));
  append(expected, be(body.size(), 8));
  append(expected, be(crc64(body), 8));
  append(expected, body);
  const auto encoded = encode_message(m);
  ASSERT_TRUE(encoded) << encoded.error().message;
  EXPECT_EQ(*encoded, expected);
  const auto decoded = decode_message(expected);
  ASSERT_TRUE(decoded) << decoded.error().message;
  EXPECT_EQ(decoded->header.type, "RTS_COMMAND");
  EXPECT_EQ(decoded->message_id, 9u);
  ASSERT_EQ(decoded->metadata.size(), 1u);
  EXPECT_EQ(decoded->metadata[0].value, "SUCCESS");
  const auto back = decode_command(decoded->content);
  ASSERT_TRUE(back);
  EXPECT_EQ(back->id, 42u);
  EXPECT_EQ(back->name, reply.name);
  EXPECT_EQ(back->content, reply.content);
}

TEST(IgtlGolden, TrackingDataAndPoints) {
  const Message tm = golden("tdata__test_tdata_message.bin");
  const auto t = decode_tdata(tm.content);
  ASSERT_TRUE(t);
  ASSERT_EQ(t->size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ((*t)[i].name, "Tracker" + std::to_string(i));
    EXPECT_EQ((*t)[i].type, 2);
    expect_reference_transform((*t)[i].matrix);
  }
  EXPECT_EQ(*encode_tdata(*t), tm.content);
  const Message pm = golden("point__test_point_message.bin");
  const auto p = decode_point(pm.content);
  ASSERT_TRUE(p);
  ASSERT_EQ(p->size(), 3u);
  EXPECT_EQ((*p)[1].name, "POINT_DESCRIPTION_1");
  EXPECT_EQ((*p)[1].group, "Landmark");
  EXPECT_EQ((*p)[1].owner, "IMAGE_0");
  EXPECT_EQ((*p)[1].rgba, (std::array<std::uint8_t, 4>{0, 255, 0, 255}));
  EXPECT_NEAR((*p)[2].position.z(), 50, 1e-6);
  EXPECT_NEAR((*p)[0].radius, 5, 1e-6);
  EXPECT_EQ(*encode_point(*p), pm.content);
}

TEST(IgtlGolden, Image) {
  const Message m = golden("image__test_image_message.bin");
  const auto im = decode_image(m.content);
  ASSERT_TRUE(im) << im.error().message;
  EXPECT_EQ(im->scalar_type, 3);
  EXPECT_EQ(im->endian, 2);
  EXPECT_EQ(im->coordinate, 1);
  EXPECT_EQ(im->size, (std::array<std::uint16_t, 3>{50, 50, 1}));
  EXPECT_EQ(im->subvolume_size, im->size);
  EXPECT_EQ(im->voxels.size(), 2500u);
  EXPECT_NEAR(im->matrix(0, 0), -0.954892, 1e-5);  // i direction, spacing 1
  EXPECT_EQ(*encode_image(*im), m.content);
}

TEST(IgtlGolden, Version2WithMetadata) {
  for (const char* name : {"transformFormat2__test_transform_message_Format2.bin", "positionFormat2__test_position_messageFormat2.bin",
                           "tdataFormat2__test_tdata_messageFormat2.bin", "commandFormat2__test_command_messageFormat2.bin"}) {
    const Message m = golden(name);
    EXPECT_EQ(m.header.version, 2) << name;
    EXPECT_EQ(m.message_id, 1u) << name;
    ASSERT_EQ(m.metadata.size(), 2u) << name;
    EXPECT_EQ(m.metadata[0].key, "First patient age");
    EXPECT_EQ(m.metadata[0].value, "22");
    EXPECT_EQ(m.metadata[1].key, "Second patient age");
    EXPECT_EQ(m.metadata[1].value, "25");
    EXPECT_EQ(m.metadata[1].encoding, 3);
  }
  const Message t = golden("transformFormat2__test_transform_message_Format2.bin");
  const auto T = decode_transform(t.content);
  ASSERT_TRUE(T);
  expect_reference_transform(*T);
}

TEST(IgtlMalformed, EachKindIsAProtocolError) {
  const Bytes good = read("transform__test_transform_message.bin");
  // Truncated header.
  EXPECT_EQ(decode_header(ByteView(good).first(57)).error().code, Errc::protocol);
  // Bad CRC: one body byte flipped.
  Bytes flipped = good;
  flipped[70] ^= 0x01;
  const auto crc = decode_message(flipped);
  ASSERT_FALSE(crc);
  EXPECT_EQ(crc.error().code, Errc::protocol);
  EXPECT_NE(crc.error().message.find("CRC"), std::string::npos) << crc.error().message;
  // Oversized body: refused from the header alone.
  auto header = decode_header(good);
  ASSERT_TRUE(header);
  header->body_size = 1ull << 40;
  EXPECT_EQ(check_body_size(*header).error().code, Errc::protocol);
  // Body shorter or longer than the header says.
  EXPECT_EQ(decode_message(ByteView(good).first(good.size() - 1)).error().code, Errc::protocol);
  Bytes longer = good;
  longer.push_back(0);
  EXPECT_EQ(decode_message(longer).error().code, Errc::protocol);
  // Unknown version, empty or binary type.
  Bytes version = good;
  version[1] = 9;
  EXPECT_EQ(decode_header(version).error().code, Errc::protocol);
  Bytes empty_type = good;
  std::fill(empty_type.begin() + 2, empty_type.begin() + 14, 0);
  EXPECT_EQ(decode_header(empty_type).error().code, Errc::protocol);
  Bytes binary = good;
  binary[3] = 0x07;
  EXPECT_EQ(decode_header(binary).error().code, Errc::protocol);
  EXPECT_TRUE(is_known_type("TRANSFORM"));
  EXPECT_FALSE(is_known_type("FOOBAR"));
  // Contents of the wrong size.
  EXPECT_EQ(decode_transform(Bytes(47)).error().code, Errc::protocol);
  EXPECT_EQ(decode_position(Bytes(20)).error().code, Errc::protocol);
  EXPECT_EQ(decode_tdata(Bytes(71)).error().code, Errc::protocol);
  EXPECT_EQ(decode_point(Bytes(135)).error().code, Errc::protocol);
  EXPECT_EQ(decode_status(Bytes(10)).error().code, Errc::protocol);
  EXPECT_EQ(decode_string(Bytes{0, 3, 0, 9, 'a'}).error().code, Errc::protocol);
  EXPECT_EQ(decode_command(Bytes(100)).error().code, Errc::protocol);
  EXPECT_EQ(decode_image(Bytes(71)).error().code, Errc::protocol);
  // A version-2 body whose metadata sizes do not add up.
  Bytes v2 = read("transformFormat2__test_transform_message_Format2.bin");
  v2[58 + 7] += 1;  // metadata size
  auto h2 = decode_header(v2);
  ASSERT_TRUE(h2);
  h2->crc = crc64(ByteView(v2).subspan(kHeaderSize));  // a correct CRC over the bad body
  EXPECT_EQ(decode_body(*h2, ByteView(v2).subspan(kHeaderSize)).error().code, Errc::protocol);
}

TEST(IgtlMalformed, ThousandsOfRandomMutationsNeverCrash) {
  // Random byte flips, truncations and garbage over every reference message: each decode either
  // succeeds or returns an error; under ASan a crash or overread fails the run.
  std::mt19937 rng(7);
  int refused = 0;
  for (const auto& entry : std::filesystem::directory_iterator(kDir)) {
    if (entry.path().extension() != ".bin") continue;
    const Bytes good = read(entry.path().filename().string());
    for (int k = 0; k < 300; ++k) {
      Bytes b = good;
      const int flips = 1 + static_cast<int>(rng() % 8);
      for (int f = 0; f < flips; ++f) b[rng() % b.size()] = static_cast<std::uint8_t>(rng());
      if (rng() % 3 == 0) b.resize(rng() % b.size());
      auto m = decode_message(b);
      if (!m) {
        ++refused;
        continue;
      }
      // Whatever decodes must survive its content decoder too.
      const std::string& t = m->header.type;
      if (t == "TRANSFORM") (void)decode_transform(m->content);
      if (t == "POSITION") (void)decode_position(m->content);
      if (t == "TDATA") (void)decode_tdata(m->content);
      if (t == "POINT") (void)decode_point(m->content);
      if (t == "STATUS") (void)decode_status(m->content);
      if (t == "STRING") (void)decode_string(m->content);
      if (t == "IMAGE") (void)decode_image(m->content);
      if (t == "COMMAND") (void)decode_command(m->content);
    }
  }
  EXPECT_GT(refused, 3000);  // nearly every mutation breaks the CRC or a size
}

TEST(IgtlEncode, RefusesFieldsTooLongAndRoundTripsTimestamps) {
  Message m;
  m.header.type = "TRANSFORM";
  m.header.device_name = std::string(21, 'x');
  EXPECT_EQ(encode_message(m).error().code, Errc::invalid_argument);
  m.header.device_name = "StylusTipToReference";  // exactly 20: fits, without a NUL
  m.content = encode_transform(Eigen::Matrix4d::Identity());
  const auto bytes = encode_message(m);
  ASSERT_TRUE(bytes);
  EXPECT_EQ(decode_message(*bytes)->header.device_name, "StylusTipToReference");
  EXPECT_FALSE(encode_tdata({TrackingElement{std::string(21, 'n'), 2, Eigen::Matrix4d::Identity()}}));
  const double t = 1765756800.25;
  EXPECT_NEAR(from_wire_timestamp(to_wire_timestamp(t)), t, 1e-9);
  EXPECT_EQ(to_wire_timestamp(1.5), (1ull << 32) | 0x80000000ull);
}

}  // namespace
}  // namespace ignav::streaming::igtl
