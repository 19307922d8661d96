// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/io/sequence_io.hpp"

#include <algorithm>
#include <cmath>
#include <cerrno>
#include <cstring>
#include <utility>
#include <optional>
#include <set>

#include <fmt/format.h>

#include "metaimage.hpp"
#include "text_util.hpp"

namespace ignav::io {
namespace {

constexpr std::string_view kFramePrefix = "Seq_Frame";

std::string_view nrrd_name(ScalarType t) {
  switch (t) {
    case ScalarType::uint8: return "uint8";
    case ScalarType::int8: return "int8";
    case ScalarType::uint16: return "uint16";
    case ScalarType::int16: return "int16";
    case ScalarType::uint32: return "uint32";
    case ScalarType::int32: return "int32";
    case ScalarType::float32: return "float";
    case ScalarType::float64: return "double";
  }
  return "uint8";
}

std::optional<ToolStatus> parse_status(std::string_view s) {
  if (s == "OK") return ToolStatus::ok;
  if (s == "MISSING") return ToolStatus::missing;
  if (s == "OUT_OF_VIEW") return ToolStatus::out_of_view;
  if (s == "INVALID" || s == "OUT_OF_VOLUME" || s == "REQ_TIMEOUT" || s == "UNKNOWN" || s == "DISABLED") {
    return ToolStatus::invalid;
  }
  return std::nullopt;
}

std::string matrix_text(const Eigen::Matrix4d& T) {
  std::string out;
  for (int i = 0; i < 16; ++i) {
    if (i) out += ' ';
    out += detail::format_double(T(i / 4, i % 4));
  }
  return out;
}

std::string frame_lines(const SequenceFrame& frame, std::size_t index, std::string_view separator) {
  std::string out;
  const std::string prefix = fmt::format("{}{:04d}_", kFramePrefix, index);
  for (const auto& [key, value] : frame.fields) out += fmt::format("{}{}{}{}\n", prefix, key, separator, value);
  for (const auto& [name, t] : frame.transforms) {
    out += fmt::format("{}{}Transform{}{}\n", prefix, name, separator, matrix_text(t.T));
    // PLUS knows no AMBIGUOUS: such a pose is not valid, which PLUS spells INVALID.
    const std::string_view status = t.status == ToolStatus::ambiguous ? "INVALID" : to_string(t.status);
    out += fmt::format("{}{}TransformStatus{}{}\n", prefix, name, separator, status);
  }
  // Timestamp last: the streaming writer relies on it to mark a frame as completely written.
  out += fmt::format("{}Timestamp{}{}\n", prefix, separator, detail::format_double(frame.timestamp_s));
  return out;
}

/// A sequence without images marks each frame ImageStatus = INVALID (PLUS's layout, and ours when
/// written); the mark says nothing more, so it is not kept as a frame field.
void drop_no_image_marks(Sequence& s) {
  if (s.images.width * s.images.height > 0) return;
  for (SequenceFrame& f : s.frames)
    if (const auto it = f.fields.find("ImageStatus"); it != f.fields.end() && it->second == "INVALID") f.fields.erase(it);
}

Result<void> validate(const Sequence& s) {
  for (std::size_t i = 0; i < s.frames.size(); ++i) {
    const SequenceFrame& f = s.frames[i];
    if (!std::isfinite(f.timestamp_s)) return fail(Errc::invalid_argument, fmt::format("frame {}: timestamp is NaN or Inf", i));
    for (const auto& [name, t] : f.transforms) {
      if (name.empty() || name.find_first_of(" =:\n") != std::string::npos) {
        return fail(Errc::invalid_argument, fmt::format("frame {}: transform name '{}' is not a valid field name", i, name));
      }
      if (!t.T.allFinite()) return fail(Errc::invalid_argument, fmt::format("frame {}: {} holds NaN or Inf", i, name));
      if ((t.T.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff() > 1e-6)
        return fail(Errc::invalid_argument, fmt::format("frame {}: {}'s last row is not 0 0 0 1", i, name));
    }
    for (const auto& [key, value] : f.fields) {
      if (key.find_first_of(" =:\n") != std::string::npos || value.find('\n') != std::string::npos) {
        return fail(Errc::invalid_argument, fmt::format("frame {}: field '{}' cannot be written", i, key));
      }
    }
  }
  const auto& im = s.images;
  if (im.width * im.height > 0 &&
      im.pixels.size() != im.width * im.height * s.frames.size() * size_of(im.type)) {
    return fail(Errc::invalid_argument,
                fmt::format("images are {}x{} {} for {} frames, which needs {} bytes, but {} are given", im.width,
                            im.height, to_string(im.type), s.frames.size(),
                            im.width * im.height * s.frames.size() * size_of(im.type), im.pixels.size()));
  }
  return {};
}

/// Collects Seq_FrameNNNN_ fields into frames. In a complete file, every frame up to frame_count
/// must have a Timestamp; in a cut-short one, frames without it (the last, half-written) are dropped.
class FrameCollector {
 public:
  /// Returns true when key was a frame field (consumed), false for an ordinary header field.
  Result<bool> add(std::string_view key, std::string_view value, std::size_t line) {
    if (!key.starts_with(kFramePrefix)) return false;
    const std::string_view rest = key.substr(kFramePrefix.size());
    const auto underscore = rest.find('_');
    const auto index = detail::parse_int(rest.substr(0, underscore));
    if (underscore == std::string_view::npos || !index || *index < 0 || *index > 100'000'000) {
      return fail(Errc::invalid_argument, fmt::format("line {}: '{}' is not a Seq_FrameNNNN_Field name", line, key));
    }
    const std::string_view field = rest.substr(underscore + 1);
    Pending& f = frames_[static_cast<std::size_t>(*index)];
    const std::string where = fmt::format("line {}: frame {} {}", line, *index, field);
    if (field == "Timestamp") {
      const auto t = detail::parse_double(value);
      if (!t) return fail(Errc::invalid_argument, fmt::format("{} '{}' is not a finite number", where, value));
      f.frame.timestamp_s = *t;
      f.has_timestamp = true;
    } else if (field.ends_with("TransformStatus")) {
      const std::string name(field.substr(0, field.size() - std::string_view("TransformStatus").size()));
      const auto status = parse_status(value);
      if (!status) return fail(Errc::invalid_argument, fmt::format("{} '{}' is not OK, MISSING, OUT_OF_VIEW or INVALID", where, value));
      f.frame.transforms[name].status = *status;
    } else if (field.ends_with("Transform")) {
      const std::string name(field.substr(0, field.size() - std::string_view("Transform").size()));
      auto numbers = detail::parse_numbers(value, line);
      if (!numbers) return fail(numbers.error(), fmt::format("frame {} {}: ", *index, field));
      if (numbers->size() != 16) {
        return fail(Errc::invalid_argument, fmt::format("{} has {} numbers, expected 16 (4x4 row-major)", where, numbers->size()));
      }
      Eigen::Matrix4d T;
      for (int i = 0; i < 16; ++i) T(i / 4, i % 4) = (*numbers)[static_cast<std::size_t>(i)];
      // An affine transform (PLUS's ImageToProbe holds a scale, so not necessarily rigid): its last row is 0 0 0 1.
      if ((T.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff() > 1e-6)
        return fail(Errc::invalid_argument, fmt::format("{}: the last row is {} {} {} {}, expected 0 0 0 1 (a 4x4 affine transform, row-major)",
                                                        where, T(3, 0), T(3, 1), T(3, 2), T(3, 3)));
      f.frame.transforms[name].T = T;
    } else {
      f.frame.fields[std::string(field)] = std::string(value);
    }
    return true;
  }

  Result<std::vector<SequenceFrame>> finish(std::optional<std::size_t> frame_count, bool complete) {
    std::vector<SequenceFrame> out;
    std::size_t expected = 0;
    for (auto& [index, pending] : frames_) {
      if (index != expected) {
        if (!complete) break;  // frames after a gap cannot have been flushed in order
        return fail(Errc::invalid_argument, fmt::format("frame {} is missing (the next frame is {})", expected, index));
      }
      if (!pending.has_timestamp) {
        if (!complete) break;
        return fail(Errc::invalid_argument, fmt::format("frame {} has no Timestamp", index));
      }
      out.push_back(std::move(pending.frame));
      ++expected;
    }
    if (complete && frame_count && *frame_count != out.size()) {
      return fail(Errc::invalid_argument,
                  fmt::format("the header declares {} frames but {} frames have fields", *frame_count, out.size()));
    }
    return out;
  }

 private:
  struct Pending {
    SequenceFrame frame;
    bool has_timestamp = false;
  };
  std::map<std::size_t, Pending> frames_;
};

Result<std::vector<std::size_t>> sizes_of(std::string_view value, std::string_view what) {
  auto numbers = detail::parse_numbers(value);
  if (!numbers) return fail(numbers.error(), std::string(what) + ": ");
  std::vector<std::size_t> out;
  for (double n : *numbers) {
    if (n < 0 || n != std::floor(n)) return fail(Errc::invalid_argument, fmt::format("{} '{}' is not a list of counts", what, value));
    out.push_back(static_cast<std::size_t>(n));
  }
  return out;
}

Result<void> read_pixels(Sequence& s, std::string_view data, bool compressed, bool big_endian, std::size_t frames) {
  auto& im = s.images;
  constexpr std::size_t kMaxSide = 65536;  // also keeps the byte count below from overflowing
  if (im.width > kMaxSide || im.height > kMaxSide || frames > 100'000'000) {
    return fail(Errc::invalid_argument, fmt::format("image size {}x{} x {} frames is out of range", im.width, im.height, frames));
  }
  const std::size_t need = im.width * im.height * frames * size_of(im.type);
  std::string inflated;
  if (compressed) {
    auto raw = detail::gunzip(data);
    if (!raw) return std::unexpected(raw.error());
    inflated = std::move(*raw);
    data = inflated;
  }
  if (data.size() < need) {
    return fail(Errc::io, fmt::format("image data is truncated: {} frames of {}x{} {} need {} bytes, the file has {}",
                                      frames, im.width, im.height, to_string(im.type), need, data.size()));
  }
  im.pixels.assign(data.begin(), data.begin() + static_cast<std::ptrdiff_t>(need));
  // Pixels are kept little-endian in memory, whatever the file had.
  if (big_endian) detail::byteswap_inplace(reinterpret_cast<char*>(im.pixels.data()), size_of(im.type), need / size_of(im.type));
  return {};
}

Result<Sequence> read_metaimage(const std::filesystem::path& path, std::string_view bytes) {
  Sequence s;
  FrameCollector collector;
  std::optional<std::vector<std::size_t>> dims;
  std::optional<std::string> data_file;
  std::size_t data_offset = 0;
  std::size_t pos = 0;
  std::size_t line = 0;
  bool compressed = false;
  bool big_endian = false;
  bool other_type = false;
  std::size_t channels = 1;
  while (pos < bytes.size()) {
    const auto end = bytes.find('\n', pos);
    if (end == std::string_view::npos) break;  // a last line without newline was cut mid-write
    std::string_view text = bytes.substr(pos, end - pos);
    pos = end + 1;
    ++line;
    if (!text.empty() && text.back() == '\r') text.remove_suffix(1);
    if (detail::trim(text).empty()) continue;
    const auto eq = text.find('=');
    if (eq == std::string_view::npos) {
      return fail(Errc::invalid_argument, fmt::format("line {}: expected 'Key = Value', got '{}'", line, text.substr(0, 60)));
    }
    const std::string_view key = detail::trim(text.substr(0, eq));
    const std::string_view value = detail::trim(text.substr(eq + 1));
    if (line == 1 && key != "ObjectType") {
      return fail(Errc::io, "not a MetaImage sequence: the first field is not ObjectType");
    }
    auto frame_field = collector.add(key, value, line);
    if (!frame_field) return std::unexpected(frame_field.error());
    if (*frame_field) continue;
    if (key == "DimSize") {
      auto d = sizes_of(value, "DimSize");
      if (!d) return std::unexpected(d.error());
      dims = std::move(*d);
    } else if (key == "ElementType") {
      // PLUS writes tracker-only sequences (DimSize 0 0 N) with MET_OTHER: no pixels, no pixel type.
      other_type = value == "MET_OTHER";
      const auto t = detail::met_type(value);
      if (!t && !other_type)
        return fail(Errc::invalid_argument,
                    fmt::format("ElementType '{}' is not supported (MET_UCHAR, MET_CHAR, MET_USHORT, MET_SHORT, MET_UINT, MET_INT, MET_FLOAT, "
                                "MET_DOUBLE, or MET_OTHER without images)",
                                value));
      if (t) s.images.type = *t;
    } else if (key == "CompressedData") {
      compressed = detail::iequals(value, "True");
    } else if (key == "BinaryDataByteOrderMSB" || key == "ElementByteOrderMSB") {
      big_endian = detail::iequals(value, "True");
    } else if (key == "ElementNumberOfChannels") {
      const auto c = detail::parse_int(value);
      if (!c || *c < 1) return fail(Errc::invalid_argument, fmt::format("ElementNumberOfChannels '{}'", value));
      channels = static_cast<std::size_t>(*c);
    } else if (key == "ElementDataFile") {
      data_file = std::string(value);
      data_offset = pos;
      break;  // data (if LOCAL) follows
    }
    s.header[std::string(key)] = std::string(value);
  }
  if (line == 0)
    return fail(Errc::io, bytes.empty() ? std::string("the file is empty: not a sequence (a recording keeps its header from its start)")
                                        : std::string("not a MetaImage sequence: no complete header line"));
  s.complete = data_file.has_value();
  if (!dims || dims->size() < 3) {
    if (s.complete) return fail(Errc::invalid_argument, "DimSize is missing or has fewer than 3 values");
    dims = std::vector<std::size_t>{0, 0, 0};
  }
  if (channels != 1) return fail(Errc::invalid_argument, fmt::format("{} channels per pixel; only 1 is supported", channels));
  auto frames = collector.finish(s.complete ? std::optional<std::size_t>((*dims)[2]) : std::nullopt, s.complete);
  if (!frames) return std::unexpected(frames.error());
  s.frames = std::move(*frames);
  s.images.width = (*dims)[0];
  s.images.height = (*dims)[1];
  if (other_type && s.images.width * s.images.height > 0)
    return fail(Errc::invalid_argument, fmt::format("ElementType MET_OTHER names no pixel type, but DimSize gives images of {}x{}",
                                                    s.images.width, s.images.height));
  if (s.images.width * s.images.height > 0 && s.complete) {
    std::string external;
    std::string_view data;
    if (*data_file == "LOCAL") {
      data = bytes.substr(data_offset);
    } else {
      auto raw = detail::read_file(path.parent_path() / *data_file);
      if (!raw) return std::unexpected(raw.error());
      external = std::move(*raw);
      data = external;
    }
    if (auto ok = read_pixels(s, data, compressed, big_endian, s.frames.size()); !ok) return std::unexpected(ok.error());
  } else {
    s.images.width = s.images.height = 0;
  }
  drop_no_image_marks(s);
  return s;
}

Result<Sequence> read_nrrd(const std::filesystem::path& path, std::string_view bytes) {
  if (!bytes.starts_with("NRRD000")) return fail(Errc::io, "not a NRRD file: it does not start with 'NRRD000'");
  Sequence s;
  FrameCollector collector;
  std::optional<std::vector<std::size_t>> sizes;
  std::string encoding = "raw";
  bool big_endian = false;
  std::optional<std::string> data_file;
  std::size_t pos = bytes.find('\n');
  if (pos == std::string_view::npos) return fail(Errc::io, "NRRD header is truncated");
  ++pos;
  std::size_t line = 1;
  bool header_done = false;
  while (pos < bytes.size()) {
    const auto end = bytes.find('\n', pos);
    if (end == std::string_view::npos) return fail(Errc::io, "NRRD header is truncated (no blank line before the data)");
    std::string_view text = bytes.substr(pos, end - pos);
    pos = end + 1;
    ++line;
    if (!text.empty() && text.back() == '\r') text.remove_suffix(1);
    if (text.empty()) {
      header_done = true;
      break;
    }
    if (text.front() == '#') continue;
    const auto kv = text.find(":=");
    if (kv != std::string_view::npos) {
      const std::string_view key = text.substr(0, kv);
      const std::string_view value = text.substr(kv + 2);
      auto frame_field = collector.add(key, detail::trim(value), line);
      if (!frame_field) return std::unexpected(frame_field.error());
      if (!*frame_field) s.header[std::string(key)] = std::string(value);
      continue;
    }
    const auto colon = text.find(": ");
    if (colon == std::string_view::npos) return fail(Errc::invalid_argument, fmt::format("line {}: expected 'field: value'", line));
    const std::string_view key = text.substr(0, colon);
    const std::string_view value = detail::trim(text.substr(colon + 2));
    if (key == "sizes") {
      auto d = sizes_of(value, "sizes");
      if (!d) return std::unexpected(d.error());
      sizes = std::move(*d);
    } else if (key == "type") {
      const auto t = detail::nrrd_type(value);
      if (!t) return fail(Errc::invalid_argument, fmt::format("NRRD type '{}' is not supported", value));
      s.images.type = *t;
    } else if (key == "encoding") {
      encoding = std::string(value);
    } else if (key == "endian") {
      big_endian = value == "big";
    } else if (key == "data file" || key == "datafile") {
      data_file = std::string(value);
    }
    s.header[std::string(key)] = std::string(value);
  }
  if (!header_done && !data_file) return fail(Errc::io, "NRRD header is truncated");
  if (!sizes || sizes->size() != 3) return fail(Errc::invalid_argument, "a sequence NRRD needs 'sizes' with 3 values");
  auto frames = collector.finish((*sizes)[2], true);
  if (!frames) return std::unexpected(frames.error());
  s.frames = std::move(*frames);
  s.images.width = (*sizes)[0];
  s.images.height = (*sizes)[1];
  if (encoding != "raw" && encoding != "gzip" && encoding != "gz") {
    return fail(Errc::invalid_argument, fmt::format("NRRD encoding '{}' is not supported (raw or gzip)", encoding));
  }
  std::string external;
  std::string_view data = bytes.substr(pos);
  if (data_file) {
    auto raw = detail::read_file(path.parent_path() / *data_file);
    if (!raw) return std::unexpected(raw.error());
    external = std::move(*raw);
    data = external;
  }
  if (auto ok = read_pixels(s, data, encoding != "raw", big_endian, s.frames.size()); !ok) return std::unexpected(ok.error());
  // Transform-only sequences carry a 1x1 placeholder image marked INVALID in every frame.
  const bool placeholder = s.images.width == 1 && s.images.height == 1 &&
                           std::all_of(s.frames.begin(), s.frames.end(), [](const SequenceFrame& f) {
                             const auto it = f.fields.find("ImageStatus");
                             return it != f.fields.end() && it->second == "INVALID";
                           });
  if (placeholder) s.images = SequenceImages{};
  drop_no_image_marks(s);
  return s;
}

enum class SequenceFormat { metaimage, nrrd };

std::optional<SequenceFormat> sequence_format(const std::filesystem::path& path) {
  const std::string s = detail::suffix(path);
  if (s == ".igs.mha" || s == ".seq.mha" || s == ".mha" || s == ".igs.mhd" || s == ".mhd") return SequenceFormat::metaimage;
  if (s == ".seq.nrrd" || s == ".igs.nrrd" || s == ".nrrd") return SequenceFormat::nrrd;
  return std::nullopt;
}

std::string metaimage_header(std::size_t width, std::size_t height, ScalarType type,
                             const std::map<std::string, std::string>& extra, std::string_view frame_count) {
  std::string out = "ObjectType = Image\nNDims = 3\nAnatomicalOrientation = RAI\nBinaryData = True\n"
                    "BinaryDataByteOrderMSB = False\nCenterOfRotation = 0 0 0\nCompressedData = False\n";
  // Without images PLUS writes MET_OTHER and XX for the ultrasound fields, and so does ignav, so
  // that PLUS and Slicer's Sequences module take the file as theirs.
  const bool images = width * height > 0;
  out += fmt::format("DimSize = {} {} {}\n", width, height, frame_count);
  out += fmt::format("ElementNumberOfChannels = 1\nElementSpacing = 1 1 1\nElementType = {}\n", images ? detail::met_name(type) : "MET_OTHER");
  out += "Kinds = domain domain list\nOffset = 0 0 0\nTransformMatrix = 1 0 0 0 1 0 0 0 1\n";
  if (!images) {
    for (const char* key : {"UltrasoundImageOrientation", "UltrasoundImageType"})
      if (!extra.contains(key)) out += fmt::format("{} = XX\n", key);
  }
  static const std::set<std::string> kOwn{"ObjectType", "NDims", "AnatomicalOrientation", "BinaryData",
                                          "BinaryDataByteOrderMSB", "CenterOfRotation", "CompressedData", "DimSize",
                                          "ElementNumberOfChannels", "ElementSpacing", "ElementType", "Kinds",
                                          "Offset", "TransformMatrix", "ElementDataFile", "CompressedDataSize",
                                          "ElementByteOrderMSB"};
  for (const auto& [key, value] : extra) {
    if (!kOwn.contains(key)) out += fmt::format("{} = {}\n", key, value);
  }
  return out;
}

}  // namespace

std::vector<std::string> Sequence::transform_names() const {
  std::set<std::string> names;
  for (const auto& f : frames) {
    for (const auto& [name, t] : f.transforms) names.insert(name);
  }
  return {names.begin(), names.end()};
}

Result<Sequence> read_sequence(const std::filesystem::path& path) {
  const auto format = sequence_format(path);
  if (!format) {
    return fail(Errc::invalid_argument,
                fmt::format("{}: unknown sequence extension '{}'; expected .igs.mha, .mha, .mhd, .seq.nrrd or .nrrd",
                            path.string(), detail::suffix(path)));
  }
  auto bytes = detail::read_file(path);
  if (!bytes) return std::unexpected(bytes.error());
  auto s = *format == SequenceFormat::metaimage ? read_metaimage(path, *bytes) : read_nrrd(path, *bytes);
  if (!s) return fail(s.error(), path.string() + ": ");
  if (auto ok = validate(*s); !ok) return fail(ok.error(), path.string() + ": ");
  return s;
}

Result<void> write_sequence(const std::filesystem::path& path, const Sequence& sequence) {
  const auto format = sequence_format(path);
  if (!format || detail::suffix(path) == ".mhd") {
    return fail(Errc::invalid_argument,
                fmt::format("{}: cannot write sequences as '{}'; use .igs.mha, .mha or .seq.nrrd", path.string(),
                            detail::suffix(path)));
  }
  if (auto ok = validate(sequence); !ok) return ok;
  const auto& im = sequence.images;
  const bool has_images = im.width * im.height > 0;
  std::string out;
  if (*format == SequenceFormat::metaimage) {
    out = metaimage_header(has_images ? im.width : 0, has_images ? im.height : 0, im.type, sequence.header,
                           std::to_string(sequence.frames.size()));
    for (std::size_t i = 0; i < sequence.frames.size(); ++i) {
      SequenceFrame f = sequence.frames[i];
      if (!has_images) f.fields.try_emplace("ImageStatus", "INVALID");  // as PLUS marks a frame without an image
      out += frame_lines(f, i, " = ");
    }
    out += "ElementDataFile = LOCAL\n";
    if (has_images) out.append(reinterpret_cast<const char*>(im.pixels.data()), im.pixels.size());
  } else {
    // NRRD needs sizes >= 1: a transform-only sequence carries a 1x1 uint8 image marked INVALID.
    const std::size_t w = has_images ? im.width : 1;
    const std::size_t h = has_images ? im.height : 1;
    const ScalarType type = has_images ? im.type : ScalarType::uint8;
    out = fmt::format("NRRD0004\n# PLUS-style sequence written by ignav\ntype: {}\ndimension: 3\nsizes: {} {} {}\n"
                      "kinds: domain domain list\nencoding: raw\nendian: little\n",
                      nrrd_name(type), w, h, sequence.frames.size());
    for (const auto& [key, value] : sequence.header) {
      if (key.find(' ') == std::string::npos && key.find(':') == std::string::npos &&
          !std::set<std::string>{"type", "dimension", "sizes", "kinds", "encoding", "endian", "space", "data file"}.contains(key)) {
        out += fmt::format("{}:={}\n", key, value);
      }
    }
    for (std::size_t i = 0; i < sequence.frames.size(); ++i) {
      SequenceFrame f = sequence.frames[i];
      if (!has_images) f.fields["ImageStatus"] = "INVALID";
      out += frame_lines(f, i, ":=");
    }
    out += "\n";
    if (has_images) {
      out.append(reinterpret_cast<const char*>(im.pixels.data()), im.pixels.size());
    } else {
      out.append(sequence.frames.size(), '\0');
    }
  }
  return detail::write_file(path, out);
}

SequenceFrame to_sequence_frame(const TrackingFrame& frame, double timestamp_s) {
  SequenceFrame out;
  out.timestamp_s = timestamp_s;
  for (const ToolPose& tool : frame.tools) {
    SequenceTransform t;
    t.status = tool.status;
    t.T = tool.status == ToolStatus::ok ? tool.T_tracker_tool.matrix() : Eigen::Matrix4d::Identity();
    out.transforms[wire_name(frame.tracker, tool.tool)] = t;
  }
  return out;
}

SequenceFrame to_sequence_frame(std::span<const TrackingFrame> frames, double timestamp_s) {
  SequenceFrame out;
  out.timestamp_s = timestamp_s;
  for (const auto& frame : frames)
    for (auto& [name, t] : to_sequence_frame(frame, timestamp_s).transforms) out.transforms[name] = t;
  return out;
}

// ---------------------------------------------------------------------------------------------
// SequenceWriter
// ---------------------------------------------------------------------------------------------

namespace {
constexpr int kCountWidth = 12;  // room for the frame count patched in by close()
}

Result<SequenceWriter> SequenceWriter::open(const std::filesystem::path& path) {
  const std::string s = detail::suffix(path);
  if (s != ".igs.mha" && s != ".mha" && s != ".seq.mha") {
    return fail(Errc::invalid_argument,
                fmt::format("{}: a streaming recording is written as .igs.mha or .mha, not '{}'", path.string(), s));
  }
  std::FILE* file = std::fopen(path.string().c_str(), "wb");
  if (file == nullptr) return fail(Errc::io, fmt::format("{}: cannot open for writing: {}", path.string(), std::strerror(errno)));
  const std::string placeholder(kCountWidth, ' ');
  const std::string header = metaimage_header(0, 0, ScalarType::uint8, {}, placeholder);
  const auto at = header.find("DimSize = 0 0 ") + std::string_view("DimSize = 0 0 ").size();
  if (std::fwrite(header.data(), 1, header.size(), file) != header.size() || std::fflush(file) != 0) {
    std::fclose(file);
    return fail(Errc::io, fmt::format("{}: cannot write the header", path.string()));
  }
  return SequenceWriter(file, path, static_cast<long>(at));
}

SequenceWriter::SequenceWriter(std::FILE* file, std::filesystem::path path, long dim_size_offset)
    : file_(file), path_(std::move(path)), dim_size_offset_(dim_size_offset) {}

SequenceWriter::SequenceWriter(SequenceWriter&& other) noexcept
    : file_(std::exchange(other.file_, nullptr)),
      path_(std::move(other.path_)),
      dim_size_offset_(other.dim_size_offset_),
      frames_(other.frames_) {}

SequenceWriter& SequenceWriter::operator=(SequenceWriter&& other) noexcept {
  if (this != &other) {
    (void)close();
    file_ = std::exchange(other.file_, nullptr);
    path_ = std::move(other.path_);
    dim_size_offset_ = other.dim_size_offset_;
    frames_ = other.frames_;
  }
  return *this;
}

SequenceWriter::~SequenceWriter() { (void)close(); }

Result<void> SequenceWriter::append(const SequenceFrame& frame) {
  if (file_ == nullptr) return fail(Errc::invalid_argument, fmt::format("{}: the recording is closed", path_.string()));
  Sequence one;
  one.frames.push_back(frame);
  if (auto ok = validate(one); !ok) return fail(ok.error(), fmt::format("frame {}: ", frames_));
  SequenceFrame marked = frame;
  marked.fields.try_emplace("ImageStatus", "INVALID");  // a recording holds no images, as PLUS marks it
  const std::string text = frame_lines(marked, frames_, " = ");
  if (std::fwrite(text.data(), 1, text.size(), file_) != text.size() || std::fflush(file_) != 0) {
    return fail(Errc::io, fmt::format("{}: writing frame {} failed: {}", path_.string(), frames_, std::strerror(errno)));
  }
  ++frames_;
  return {};
}

Result<void> SequenceWriter::close() {
  if (file_ == nullptr) return {};
  std::FILE* file = std::exchange(file_, nullptr);
  const std::string end = "ElementDataFile = LOCAL\n";
  bool ok = std::fwrite(end.data(), 1, end.size(), file) == end.size();
  const std::string count = fmt::format("{:<{}}", frames_, kCountWidth);
  ok = ok && std::fseek(file, dim_size_offset_, SEEK_SET) == 0;
  ok = ok && std::fwrite(count.data(), 1, count.size(), file) == count.size();
  ok = (std::fclose(file) == 0) && ok;
  if (!ok) return fail(Errc::io, fmt::format("{}: finishing the recording failed", path_.string()));
  return {};
}

}  // namespace ignav::io
