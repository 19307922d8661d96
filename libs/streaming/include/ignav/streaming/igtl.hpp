// SPDX-License-Identifier: BSD-3-Clause
// OpenIGTLink messages as pure functions on bytes: no sockets, no clocks, no allocation beyond the
// returned buffers. Written from the protocol description (openigtlink.org, "OpenIGTLink Protocol
// Specification", versions 1-3).
//
// Every message is a 58-byte header and a body, all big-endian:
//   version u16 | type char[12] | device name char[20] | timestamp u64 | body size u64 | CRC-64 u64
// The CRC is CRC-64/ECMA-182 (polynomial 0x42F0E1EBA9EA3693, no reflection, initial value and final
// xor 0) over the body. The timestamp's high 32 bits are seconds since 1970 and its low 32 bits the
// fraction of a second in units of 2^-32.
//
// Header version 2 (protocol v3) bodies are: an extended header (its own size u16, the metadata
// header's size u16, the metadata's size u32, a message id u32), the content, then the metadata:
// a count u16 and per item key size u16, value encoding u16 (IANA MIBenum, 3 = US-ASCII) and value
// size u32, followed by each item's key and value.
//
// Decoding never trusts the bytes: every size is checked against what is there and against a
// limit, and a bad CRC, a truncated header, an oversized or inconsistent body and an unknown type
// are Errc::protocol errors that name the value and what was expected.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "ignav/core/result.hpp"

namespace ignav::streaming::igtl {

inline constexpr std::size_t kHeaderSize = 58;
inline constexpr std::uint16_t kDefaultPort = 18944;

using Bytes = std::vector<std::uint8_t>;
using ByteView = std::span<const std::uint8_t>;

/// CRC-64/ECMA-182 as OpenIGTLink computes it; chain calls by passing the previous value.
[[nodiscard]] std::uint64_t crc64(ByteView data, std::uint64_t crc = 0);

/// Seconds since 1970 (fractional) to the wire's 32.32 fixed point, and back.
[[nodiscard]] std::uint64_t to_wire_timestamp(double seconds);
[[nodiscard]] double from_wire_timestamp(std::uint64_t stamp);

struct Header {
  std::uint16_t version = 1;  ///< 1, or 2 for bodies with an extended header and metadata
  std::string type;           ///< up to 12 characters, e.g. "TRANSFORM"
  std::string device_name;    ///< up to 20 characters in the header
  std::uint64_t timestamp = 0;
  std::uint64_t body_size = 0;  ///< filled by encode_message
  std::uint64_t crc = 0;        ///< filled by encode_message
};

/// The 58-byte header. Errc::protocol when fewer bytes are given (a truncated header), for a
/// version other than 1..3, or a type that is empty or not printable ASCII.
[[nodiscard]] Result<Header> decode_header(ByteView bytes);

struct MetaData {
  std::string key;
  std::uint16_t encoding = 3;  ///< IANA MIBenum; 3 = US-ASCII, 106 = UTF-8
  std::string value;
};

struct Message {
  Header header;
  std::uint32_t message_id = 0;  ///< version 2 only
  std::vector<MetaData> metadata;  ///< version 2 only
  Bytes content;                 ///< the type's content, without extended header and metadata
};

struct DecodeLimits {
  std::uint64_t max_body_bytes = 256ull << 20;  ///< larger bodies are refused before reading them
};

/// The body that follows `header`: the CRC checked, a version-2 body split into content and
/// metadata. Errc::protocol for a body of the wrong length, a bad CRC, or an inconsistent
/// extended header or metadata.
[[nodiscard]] Result<Message> decode_body(const Header& header, ByteView body, const DecodeLimits& limits = {});
/// A whole message, header and body; extra bytes after the body are an error.
[[nodiscard]] Result<Message> decode_message(ByteView bytes, const DecodeLimits& limits = {});
/// Header and body; the body size and CRC are computed. Version 2 adds the extended header and
/// metadata. invalid_argument for a type or device name too long for the header, or metadata keys
/// and values too long for their size fields.
[[nodiscard]] Result<Bytes> encode_message(const Message& message);

/// Whether the header's body size is within the limit: check before reading the body.
[[nodiscard]] Result<void> check_body_size(const Header& header, const DecodeLimits& limits = {});

// ------------------------------------------------------------------------------------------------
// Content of each message type. encode_* returns the content; decode_* refuses content of the
// wrong size with Errc::protocol.
// ------------------------------------------------------------------------------------------------

/// TRANSFORM: 12 float32, the rotation's columns then the translation (mm).
[[nodiscard]] Bytes encode_transform(const Eigen::Matrix4d& T);
[[nodiscard]] Result<Eigen::Matrix4d> decode_transform(ByteView content);

/// POSITION: position (3 float32) and orientation quaternion (x, y, z, w). Content of 12 bytes
/// (position only), 24 (x, y, z of the quaternion, w from the unit norm) or 28 is accepted.
struct Position {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();
};
[[nodiscard]] Bytes encode_position(const Position& p);
[[nodiscard]] Result<Position> decode_position(ByteView content);

/// TDATA: elements of name char[20], type u8 (1 = 3D, 2 = 6D, 3 = 5D), reserved u8, 12 float32.
struct TrackingElement {
  std::string name;
  std::uint8_t type = 2;
  Eigen::Matrix4d matrix = Eigen::Matrix4d::Identity();
};
[[nodiscard]] Result<Bytes> encode_tdata(const std::vector<TrackingElement>& elements);
[[nodiscard]] Result<std::vector<TrackingElement>> decode_tdata(ByteView content);

/// POINT: elements of name char[64], group char[32], RGBA u8[4], x y z radius float32, owner char[20].
struct PointElement {
  std::string name;
  std::string group;
  std::array<std::uint8_t, 4> rgba{255, 255, 255, 255};
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  double radius = 0.0;
  std::string owner;
};
[[nodiscard]] Result<Bytes> encode_point(const std::vector<PointElement>& elements);
[[nodiscard]] Result<std::vector<PointElement>> decode_point(ByteView content);

/// STATUS: code u16, subcode i64, error name char[20], then a NUL-terminated message.
struct Status {
  enum Code : std::uint16_t { invalid = 0, ok = 1, unknown_error = 2, panic = 3, not_found = 4, access_denied = 5, busy = 6,
                              time_out = 7, overflow = 8, checksum_error = 9, config_error = 10, resource_error = 11,
                              unknown_instruction = 12, not_ready = 13, manual_mode = 14, disabled = 15, not_present = 16,
                              unknown_version = 17, hardware_failure = 18, shutting_down = 19 };
  std::uint16_t code = ok;
  std::int64_t subcode = 0;
  std::string error_name;
  std::string message;
};
[[nodiscard]] Result<Bytes> encode_status(const Status& s);
[[nodiscard]] Result<Status> decode_status(ByteView content);

/// STRING: encoding u16, length u16, the bytes.
struct String {
  std::uint16_t encoding = 3;
  std::string value;
};
[[nodiscard]] Result<Bytes> encode_string(const String& s);
[[nodiscard]] Result<String> decode_string(ByteView content);

/// IMAGE (image header version 1): a 72-byte image header, then the voxels.
/// The header's matrix holds the i, j and k directions scaled by the spacing and the position of
/// the volume's centre, in the coordinate system `coordinate` (1 = RAS, 2 = LPS).
struct Image {
  std::uint8_t components = 1;
  std::uint8_t scalar_type = 3;  ///< 2 int8, 3 uint8, 4 int16, 5 uint16, 6 int32, 7 uint32, 10 float32, 11 float64
  std::uint8_t endian = 1;       ///< of the voxels: 1 big, 2 little
  std::uint8_t coordinate = 1;   ///< 1 RAS, 2 LPS
  std::array<std::uint16_t, 3> size{0, 0, 0};
  /// Columns: i direction * spacing, j * spacing, k * spacing, centre (row 3 is 0 0 0 1).
  Eigen::Matrix4d matrix = Eigen::Matrix4d::Identity();
  std::array<std::uint16_t, 3> subvolume_offset{0, 0, 0};
  std::array<std::uint16_t, 3> subvolume_size{0, 0, 0};  ///< the voxels carried
  Bytes voxels;
};
/// Bytes per voxel of a scalar type, 0 for an unknown type.
[[nodiscard]] std::size_t scalar_size(std::uint8_t scalar_type);
[[nodiscard]] Result<Bytes> encode_image(const Image& image);
[[nodiscard]] Result<Image> decode_image(ByteView content);

/// COMMAND and RTS_COMMAND: command id u32, name char[128], encoding u16, length u32, the command.
struct Command {
  std::uint32_t id = 0;
  std::string name;
  std::uint16_t encoding = 3;
  std::string content;
};
[[nodiscard]] Result<Bytes> encode_command(const Command& c);
[[nodiscard]] Result<Command> decode_command(ByteView content);

/// The message types this codec knows (content decoders above, plus the GET_/STT_/STP_ queries
/// with empty bodies); anything else is an unknown type to a strict receiver.
[[nodiscard]] bool is_known_type(std::string_view type);

}  // namespace ignav::streaming::igtl
