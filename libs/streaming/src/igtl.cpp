// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/streaming/igtl.hpp"

#include <algorithm>
#include <bit>
#include <cmath>

#include <fmt/format.h>

namespace ignav::streaming::igtl {
namespace {

// ------------------------------------------------------------------------------------------------
// Big-endian writing and bounds-checked reading
// ------------------------------------------------------------------------------------------------

template <class T>
void put(Bytes& out, T value) {
  using U = std::make_unsigned_t<T>;
  const auto u = static_cast<U>(value);
  for (int shift = 8 * (static_cast<int>(sizeof(T)) - 1); shift >= 0; shift -= 8) out.push_back(static_cast<std::uint8_t>(u >> shift));
}
void put_float(Bytes& out, double value) { put(out, std::bit_cast<std::uint32_t>(static_cast<float>(value))); }
/// A fixed-size, NUL-padded text field; the text must fit (a full field has no NUL, as the spec allows).
void put_text(Bytes& out, std::string_view text, std::size_t width) {
  for (std::size_t i = 0; i < width; ++i) out.push_back(i < text.size() ? static_cast<std::uint8_t>(text[i]) : 0);
}

class Reader {
 public:
  explicit Reader(ByteView bytes) : bytes_(bytes) {}
  [[nodiscard]] std::size_t left() const { return bytes_.size() - at_; }
  [[nodiscard]] bool has(std::size_t n) const { return left() >= n; }
  template <class T>
  T get() {
    using U = std::make_unsigned_t<T>;
    U u = 0;
    for (std::size_t i = 0; i < sizeof(T); ++i) u = static_cast<U>((u << 8) | bytes_[at_++]);
    return static_cast<T>(u);
  }
  double get_float() { return static_cast<double>(std::bit_cast<float>(get<std::uint32_t>())); }
  std::string get_text(std::size_t width) {
    std::string s(reinterpret_cast<const char*>(bytes_.data() + at_), width);
    at_ += width;
    const auto nul = s.find('\0');
    if (nul != std::string::npos) s.resize(nul);
    return s;
  }
  Bytes get_bytes(std::size_t n) {
    Bytes b(bytes_.begin() + static_cast<std::ptrdiff_t>(at_), bytes_.begin() + static_cast<std::ptrdiff_t>(at_ + n));
    at_ += n;
    return b;
  }

 private:
  ByteView bytes_;
  std::size_t at_ = 0;
};

std::unexpected<Error> protocol(std::string message) { return fail(Errc::protocol, std::move(message)); }

Result<void> fits(std::string_view what, std::string_view text, std::size_t width) {
  if (text.size() > width) {
    return fail(Errc::invalid_argument, fmt::format("{} '{}' has {} characters; the field holds {}", what, text, text.size(), width));
  }
  return {};
}

// The CRC table of the ECMA-182 polynomial, most significant bit first.
constexpr std::array<std::uint64_t, 256> make_crc_table() {
  std::array<std::uint64_t, 256> table{};
  constexpr std::uint64_t poly = 0x42F0E1EBA9EA3693ull;
  for (std::uint64_t i = 0; i < 256; ++i) {
    std::uint64_t c = i << 56;
    for (int k = 0; k < 8; ++k) c = (c & (1ull << 63)) ? (c << 1) ^ poly : c << 1;
    table[i] = c;
  }
  return table;
}
constexpr auto kCrcTable = make_crc_table();

void put_matrix12(Bytes& out, const Eigen::Matrix4d& T) {
  for (int c = 0; c < 4; ++c) {
    for (int r = 0; r < 3; ++r) put_float(out, T(r, c));
  }
}
Eigen::Matrix4d get_matrix12(Reader& in) {
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  for (int c = 0; c < 4; ++c) {
    for (int r = 0; r < 3; ++r) T(r, c) = in.get_float();
  }
  return T;
}

}  // namespace

std::uint64_t crc64(ByteView data, std::uint64_t crc) {
  for (std::uint8_t b : data) crc = kCrcTable[((crc >> 56) ^ b) & 0xFF] ^ (crc << 8);
  return crc;
}

std::uint64_t to_wire_timestamp(double seconds) {
  if (!(seconds >= 0) || !std::isfinite(seconds)) return 0;
  const double whole = std::floor(seconds);
  const auto fraction = static_cast<std::uint64_t>(std::min((seconds - whole) * 4294967296.0, 4294967295.0));
  return (static_cast<std::uint64_t>(whole) << 32) | fraction;
}

double from_wire_timestamp(std::uint64_t stamp) {
  return static_cast<double>(stamp >> 32) + static_cast<double>(stamp & 0xFFFFFFFFull) / 4294967296.0;
}

Result<Header> decode_header(ByteView bytes) {
  if (bytes.size() < kHeaderSize) return protocol(fmt::format("truncated header: {} bytes, a header has {}", bytes.size(), kHeaderSize));
  Reader in(bytes.first(kHeaderSize));
  Header h;
  h.version = in.get<std::uint16_t>();
  h.type = in.get_text(12);
  h.device_name = in.get_text(20);
  h.timestamp = in.get<std::uint64_t>();
  h.body_size = in.get<std::uint64_t>();
  h.crc = in.get<std::uint64_t>();
  if (h.version < 1 || h.version > 3) return protocol(fmt::format("header version {}: expected 1, 2 or 3", h.version));
  if (h.type.empty()) return protocol("the header's message type is empty");
  for (char ch : h.type) {
    if (ch < 0x20 || ch > 0x7E) return protocol(fmt::format("the header's message type holds byte 0x{:02x}; expected printable ASCII", static_cast<unsigned char>(ch)));
  }
  return h;
}

Result<void> check_body_size(const Header& header, const DecodeLimits& limits) {
  if (header.body_size > limits.max_body_bytes) {
    return protocol(fmt::format("{} message of {} body bytes exceeds the limit of {}", header.type, header.body_size, limits.max_body_bytes));
  }
  return {};
}

Result<Message> decode_body(const Header& header, ByteView body, const DecodeLimits& limits) {
  if (auto ok = check_body_size(header, limits); !ok) return std::unexpected(ok.error());
  if (body.size() != header.body_size) {
    return protocol(fmt::format("{} body has {} bytes; its header says {}", header.type, body.size(), header.body_size));
  }
  const std::uint64_t crc = crc64(body);
  if (crc != header.crc) {
    return protocol(fmt::format("{} body CRC 0x{:016x} does not match the header's 0x{:016x}", header.type, crc, header.crc));
  }
  Message m;
  m.header = header;
  if (header.version < 2) {
    m.content.assign(body.begin(), body.end());
    return m;
  }
  Reader in(body);
  if (!in.has(12)) return protocol(fmt::format("{} version-2 body of {} bytes has no room for the 12-byte extended header", header.type, body.size()));
  const auto ext_size = in.get<std::uint16_t>();
  const auto meta_header_size = in.get<std::uint16_t>();
  const auto meta_size = in.get<std::uint32_t>();
  m.message_id = in.get<std::uint32_t>();
  if (ext_size < 12 || static_cast<std::uint64_t>(ext_size) + meta_header_size + meta_size > body.size()) {
    return protocol(fmt::format("{} extended header ({} bytes) and metadata ({} + {} bytes) do not fit the {}-byte body", header.type, ext_size,
                                meta_header_size, meta_size, body.size()));
  }
  in.get_bytes(ext_size - 12u);  // a longer extended header than we know: skipped
  const std::size_t content_size = body.size() - ext_size - meta_header_size - meta_size;
  m.content = in.get_bytes(content_size);
  if (meta_header_size == 0) {
    if (meta_size != 0) return protocol(fmt::format("{} has {} metadata bytes but no metadata header", header.type, meta_size));
    return m;
  }
  if (meta_header_size < 2) return protocol(fmt::format("{} metadata header of {} bytes cannot hold its count", header.type, meta_header_size));
  const auto count = in.get<std::uint16_t>();
  if (meta_header_size != 2 + 8u * count) {
    return protocol(fmt::format("{} metadata header of {} bytes for {} items; expected {}", header.type, meta_header_size, count, 2 + 8u * count));
  }
  std::vector<std::pair<std::uint16_t, std::uint32_t>> sizes;
  std::uint64_t total = 0;
  for (std::uint16_t i = 0; i < count; ++i) {
    const auto key_size = in.get<std::uint16_t>();
    const auto encoding = in.get<std::uint16_t>();
    const auto value_size = in.get<std::uint32_t>();
    sizes.emplace_back(key_size, value_size);
    m.metadata.push_back({std::string(), encoding, std::string()});
    total += key_size + static_cast<std::uint64_t>(value_size);
  }
  if (total != meta_size) return protocol(fmt::format("{} metadata items add up to {} bytes; the extended header says {}", header.type, total, meta_size));
  for (std::uint16_t i = 0; i < count; ++i) {
    const Bytes key = in.get_bytes(sizes[i].first), value = in.get_bytes(sizes[i].second);
    m.metadata[i].key.assign(key.begin(), key.end());
    m.metadata[i].value.assign(value.begin(), value.end());
  }
  return m;
}

Result<Message> decode_message(ByteView bytes, const DecodeLimits& limits) {
  auto header = decode_header(bytes);
  if (!header) return std::unexpected(header.error());
  if (auto ok = check_body_size(*header, limits); !ok) return std::unexpected(ok.error());
  if (bytes.size() - kHeaderSize != header->body_size) {
    return protocol(fmt::format("{} message has {} bytes after its header; the header says {}", header->type, bytes.size() - kHeaderSize,
                                header->body_size));
  }
  return decode_body(*header, bytes.subspan(kHeaderSize), limits);
}

Result<Bytes> encode_message(const Message& m) {
  if (auto ok = fits("message type", m.header.type, 12); !ok) return std::unexpected(ok.error());
  if (auto ok = fits("device name", m.header.device_name, 20); !ok) return std::unexpected(ok.error());
  if (m.header.type.empty()) return fail(Errc::invalid_argument, "a message needs a type");
  Bytes body;
  if (m.header.version >= 2) {
    std::uint64_t meta_size = 0;
    for (const auto& item : m.metadata) {
      if (item.key.size() > 0xFFFF || item.value.size() > 0xFFFFFFFFull) {
        return fail(Errc::invalid_argument, fmt::format("metadata '{}': key of {} bytes (at most 65535) or value too long", item.key.substr(0, 40), item.key.size()));
      }
      meta_size += item.key.size() + item.value.size();
    }
    if (m.metadata.size() > 0xFFFF || meta_size > 0xFFFFFFFFull) return fail(Errc::invalid_argument, "too much metadata for one message");
    const std::uint16_t meta_header_size = m.metadata.empty() ? 0 : static_cast<std::uint16_t>(2 + 8 * m.metadata.size());
    put<std::uint16_t>(body, 12);
    put<std::uint16_t>(body, meta_header_size);
    put<std::uint32_t>(body, static_cast<std::uint32_t>(meta_size));
    put<std::uint32_t>(body, m.message_id);
    body.insert(body.end(), m.content.begin(), m.content.end());
    if (!m.metadata.empty()) {
      put<std::uint16_t>(body, static_cast<std::uint16_t>(m.metadata.size()));
      for (const auto& item : m.metadata) {
        put<std::uint16_t>(body, static_cast<std::uint16_t>(item.key.size()));
        put<std::uint16_t>(body, item.encoding);
        put<std::uint32_t>(body, static_cast<std::uint32_t>(item.value.size()));
      }
      for (const auto& item : m.metadata) {
        body.insert(body.end(), item.key.begin(), item.key.end());
        body.insert(body.end(), item.value.begin(), item.value.end());
      }
    }
  } else {
    body = m.content;
  }
  Bytes out;
  out.reserve(kHeaderSize + body.size());
  put<std::uint16_t>(out, m.header.version);
  put_text(out, m.header.type, 12);
  put_text(out, m.header.device_name, 20);
  put<std::uint64_t>(out, m.header.timestamp);
  put<std::uint64_t>(out, body.size());
  put<std::uint64_t>(out, crc64(body));
  out.insert(out.end(), body.begin(), body.end());
  return out;
}

// ------------------------------------------------------------------------------------------------
// Contents
// ------------------------------------------------------------------------------------------------

Bytes encode_transform(const Eigen::Matrix4d& T) {
  Bytes out;
  put_matrix12(out, T);
  return out;
}

Result<Eigen::Matrix4d> decode_transform(ByteView content) {
  if (content.size() != 48) return protocol(fmt::format("TRANSFORM content has {} bytes; expected 48 (12 float32)", content.size()));
  Reader in(content);
  return get_matrix12(in);
}

Bytes encode_position(const Position& p) {
  Bytes out;
  for (int k = 0; k < 3; ++k) put_float(out, p.position(k));
  put_float(out, p.orientation.x());
  put_float(out, p.orientation.y());
  put_float(out, p.orientation.z());
  put_float(out, p.orientation.w());
  return out;
}

Result<Position> decode_position(ByteView content) {
  if (content.size() != 12 && content.size() != 24 && content.size() != 28) {
    return protocol(fmt::format("POSITION content has {} bytes; expected 12, 24 or 28", content.size()));
  }
  Reader in(content);
  Position p;
  for (int k = 0; k < 3; ++k) p.position(k) = in.get_float();
  if (content.size() >= 24) {
    const double x = in.get_float(), y = in.get_float(), z = in.get_float();
    const double w = content.size() == 28 ? in.get_float() : std::sqrt(std::max(0.0, 1 - x * x - y * y - z * z));
    p.orientation = Eigen::Quaterniond(w, x, y, z);
  }
  return p;
}

Result<Bytes> encode_tdata(const std::vector<TrackingElement>& elements) {
  Bytes out;
  for (const auto& e : elements) {
    if (auto ok = fits("TDATA element name", e.name, 20); !ok) return std::unexpected(ok.error());
    put_text(out, e.name, 20);
    out.push_back(e.type);
    out.push_back(0);
    put_matrix12(out, e.matrix);
  }
  return out;
}

Result<std::vector<TrackingElement>> decode_tdata(ByteView content) {
  if (content.size() % 70 != 0) return protocol(fmt::format("TDATA content has {} bytes; expected a multiple of 70", content.size()));
  Reader in(content);
  std::vector<TrackingElement> out;
  while (in.left() > 0) {
    TrackingElement e;
    e.name = in.get_text(20);
    e.type = in.get<std::uint8_t>();
    in.get<std::uint8_t>();
    e.matrix = get_matrix12(in);
    out.push_back(std::move(e));
  }
  return out;
}

Result<Bytes> encode_point(const std::vector<PointElement>& elements) {
  Bytes out;
  for (const auto& e : elements) {
    if (auto ok = fits("POINT name", e.name, 64); !ok) return std::unexpected(ok.error());
    if (auto ok = fits("POINT group", e.group, 32); !ok) return std::unexpected(ok.error());
    if (auto ok = fits("POINT owner", e.owner, 20); !ok) return std::unexpected(ok.error());
    put_text(out, e.name, 64);
    put_text(out, e.group, 32);
    out.insert(out.end(), e.rgba.begin(), e.rgba.end());
    for (int k = 0; k < 3; ++k) put_float(out, e.position(k));
    put_float(out, e.radius);
    put_text(out, e.owner, 20);
  }
  return out;
}

Result<std::vector<PointElement>> decode_point(ByteView content) {
  if (content.size() % 136 != 0) return protocol(fmt::format("POINT content has {} bytes; expected a multiple of 136", content.size()));
  Reader in(content);
  std::vector<PointElement> out;
  while (in.left() > 0) {
    PointElement e;
    e.name = in.get_text(64);
    e.group = in.get_text(32);
    for (auto& c : e.rgba) c = in.get<std::uint8_t>();
    for (int k = 0; k < 3; ++k) e.position(k) = in.get_float();
    e.radius = in.get_float();
    e.owner = in.get_text(20);
    out.push_back(std::move(e));
  }
  return out;
}

Result<Bytes> encode_status(const Status& s) {
  if (auto ok = fits("STATUS error name", s.error_name, 20); !ok) return std::unexpected(ok.error());
  Bytes out;
  put<std::uint16_t>(out, s.code);
  put<std::int64_t>(out, s.subcode);
  put_text(out, s.error_name, 20);
  out.insert(out.end(), s.message.begin(), s.message.end());
  out.push_back(0);
  return out;
}

Result<Status> decode_status(ByteView content) {
  if (content.size() < 30) return protocol(fmt::format("STATUS content has {} bytes; expected at least 30", content.size()));
  Reader in(content);
  Status s;
  s.code = in.get<std::uint16_t>();
  s.subcode = in.get<std::int64_t>();
  s.error_name = in.get_text(20);
  s.message = in.get_text(in.left());
  return s;
}

Result<Bytes> encode_string(const String& s) {
  if (s.value.size() > 0xFFFF) return fail(Errc::invalid_argument, fmt::format("STRING of {} bytes; at most 65535", s.value.size()));
  Bytes out;
  put<std::uint16_t>(out, s.encoding);
  put<std::uint16_t>(out, static_cast<std::uint16_t>(s.value.size()));
  out.insert(out.end(), s.value.begin(), s.value.end());
  return out;
}

Result<String> decode_string(ByteView content) {
  if (content.size() < 4) return protocol(fmt::format("STRING content has {} bytes; expected at least 4", content.size()));
  Reader in(content);
  String s;
  s.encoding = in.get<std::uint16_t>();
  const auto length = in.get<std::uint16_t>();
  if (in.left() != length) return protocol(fmt::format("STRING says {} bytes but carries {}", length, in.left()));
  const Bytes b = in.get_bytes(length);
  s.value.assign(b.begin(), b.end());
  return s;
}

std::size_t scalar_size(std::uint8_t t) {
  switch (t) {
    case 2:
    case 3: return 1;
    case 4:
    case 5: return 2;
    case 6:
    case 7:
    case 10: return 4;
    case 11: return 8;
    default: return 0;
  }
}

Result<Bytes> encode_image(const Image& im) {
  const std::size_t voxel = scalar_size(im.scalar_type) * im.components;
  if (voxel == 0) return fail(Errc::invalid_argument, fmt::format("IMAGE scalar type {} with {} components", im.scalar_type, im.components));
  const std::size_t expected = voxel * im.subvolume_size[0] * im.subvolume_size[1] * im.subvolume_size[2];
  if (im.voxels.size() != expected) {
    return fail(Errc::invalid_argument, fmt::format("IMAGE sub-volume {}x{}x{} needs {} voxel bytes, got {}", im.subvolume_size[0],
                                                    im.subvolume_size[1], im.subvolume_size[2], expected, im.voxels.size()));
  }
  Bytes out;
  put<std::uint16_t>(out, 1);
  out.push_back(im.components);
  out.push_back(im.scalar_type);
  out.push_back(im.endian);
  out.push_back(im.coordinate);
  for (auto s : im.size) put<std::uint16_t>(out, s);
  put_matrix12(out, im.matrix);
  for (auto s : im.subvolume_offset) put<std::uint16_t>(out, s);
  for (auto s : im.subvolume_size) put<std::uint16_t>(out, s);
  out.insert(out.end(), im.voxels.begin(), im.voxels.end());
  return out;
}

Result<Image> decode_image(ByteView content) {
  if (content.size() < 72) return protocol(fmt::format("IMAGE content has {} bytes; the image header alone has 72", content.size()));
  Reader in(content);
  const auto version = in.get<std::uint16_t>();
  if (version != 1) return protocol(fmt::format("IMAGE header version {}: expected 1", version));
  Image im;
  im.components = in.get<std::uint8_t>();
  im.scalar_type = in.get<std::uint8_t>();
  im.endian = in.get<std::uint8_t>();
  im.coordinate = in.get<std::uint8_t>();
  for (auto& s : im.size) s = in.get<std::uint16_t>();
  im.matrix = get_matrix12(in);
  for (auto& s : im.subvolume_offset) s = in.get<std::uint16_t>();
  for (auto& s : im.subvolume_size) s = in.get<std::uint16_t>();
  const std::size_t voxel = scalar_size(im.scalar_type) * im.components;
  if (voxel == 0) return protocol(fmt::format("IMAGE scalar type {} with {} components is not known", im.scalar_type, im.components));
  const std::size_t expected = voxel * im.subvolume_size[0] * im.subvolume_size[1] * im.subvolume_size[2];
  if (in.left() != expected) {
    return protocol(fmt::format("IMAGE sub-volume {}x{}x{} needs {} voxel bytes; the message carries {}", im.subvolume_size[0], im.subvolume_size[1],
                                im.subvolume_size[2], expected, in.left()));
  }
  for (int k = 0; k < 3; ++k) {
    if (im.subvolume_offset[k] + im.subvolume_size[k] > im.size[k]) {
      return protocol(fmt::format("IMAGE sub-volume along axis {} ({} + {}) exceeds the volume's {}", k, im.subvolume_offset[k], im.subvolume_size[k], im.size[k]));
    }
  }
  im.voxels = in.get_bytes(expected);
  return im;
}

Result<Bytes> encode_command(const Command& c) {
  if (auto ok = fits("COMMAND name", c.name, 128); !ok) return std::unexpected(ok.error());
  Bytes out;
  put<std::uint32_t>(out, c.id);
  put_text(out, c.name, 128);
  put<std::uint16_t>(out, c.encoding);
  put<std::uint32_t>(out, static_cast<std::uint32_t>(c.content.size()));
  out.insert(out.end(), c.content.begin(), c.content.end());
  return out;
}

Result<Command> decode_command(ByteView content) {
  if (content.size() < 138) return protocol(fmt::format("COMMAND content has {} bytes; expected at least 138", content.size()));
  Reader in(content);
  Command c;
  c.id = in.get<std::uint32_t>();
  c.name = in.get_text(128);
  c.encoding = in.get<std::uint16_t>();
  const auto length = in.get<std::uint32_t>();
  if (in.left() != length) return protocol(fmt::format("COMMAND says {} bytes of command but carries {}", length, in.left()));
  const Bytes b = in.get_bytes(length);
  c.content.assign(b.begin(), b.end());
  return c;
}

bool is_known_type(std::string_view type) {
  static constexpr std::string_view known[] = {"TRANSFORM", "POSITION", "TDATA", "POINT", "STATUS", "STRING", "IMAGE", "COMMAND", "RTS_COMMAND",
                                               "GET_TRANS", "GET_POSITION", "GET_TDATA", "STT_TDATA", "STP_TDATA", "RTS_TDATA", "GET_POINT",
                                               "GET_STATUS", "GET_STRING", "GET_IMAGE", "CAPABILITY", "GET_CAPABIL"};
  return std::find(std::begin(known), std::end(known), type) != std::end(known);
}

}  // namespace ignav::streaming::igtl
