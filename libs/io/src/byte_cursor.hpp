// SPDX-License-Identifier: BSD-3-Clause
// A cursor over a file's bytes for formats that mix text tokens and binary blocks (PLY, VTK, STL).
#pragma once

#include <cctype>
#include <cstring>
#include <optional>
#include <string>
#include <string_view>

#include <fmt/format.h>

#include "ignav/core/result.hpp"
#include "text_util.hpp"

namespace ignav::io::detail {

class ByteCursor {
 public:
  explicit ByteCursor(std::string_view bytes) : bytes_(bytes) {}

  [[nodiscard]] bool at_end() const { return pos_ >= bytes_.size(); }
  [[nodiscard]] std::size_t position() const { return pos_; }
  [[nodiscard]] std::size_t remaining() const { return bytes_.size() - pos_; }
  [[nodiscard]] std::size_t line() const { return line_; }

  /// Skips whitespace (and, when comment is set, lines starting with it) and returns the next token.
  std::string_view token(char comment = '\0') {
    for (;;) {
      while (pos_ < bytes_.size() && std::isspace(static_cast<unsigned char>(bytes_[pos_])) != 0) advance();
      if (comment != '\0' && pos_ < bytes_.size() && bytes_[pos_] == comment) {
        while (pos_ < bytes_.size() && bytes_[pos_] != '\n') advance();
        continue;
      }
      break;
    }
    const std::size_t start = pos_;
    while (pos_ < bytes_.size() && std::isspace(static_cast<unsigned char>(bytes_[pos_])) == 0) ++pos_;
    return bytes_.substr(start, pos_ - start);
  }

  /// The rest of the current line (without the newline), and moves past it.
  std::string_view rest_of_line() {
    const std::size_t start = pos_;
    while (pos_ < bytes_.size() && bytes_[pos_] != '\n') ++pos_;
    std::string_view out = bytes_.substr(start, pos_ - start);
    if (pos_ < bytes_.size()) advance();
    if (!out.empty() && out.back() == '\r') out.remove_suffix(1);
    return out;
  }

  /// True when the bytes at the cursor start with prefix (nothing is consumed).
  [[nodiscard]] bool peek_starts_with(std::string_view prefix) const {
    return bytes_.substr(pos_).starts_with(prefix);
  }

  /// Moves past the end of the current line (binary blocks start on the next line).
  void skip_line() { (void)rest_of_line(); }

  Result<double> number(std::string_view what) {
    const std::string_view t = token();
    if (t.empty()) return fail(Errc::io, fmt::format("file is truncated: it ends where {} was expected (line {})", what, line_));
    const auto v = parse_double(t);
    if (!v) return fail(Errc::invalid_argument, fmt::format("line {}: {} '{}' is not a finite number", line_, what, t));
    return *v;
  }

  Result<long long> integer(std::string_view what) {
    const std::string_view t = token();
    if (t.empty()) return fail(Errc::io, fmt::format("file is truncated: it ends where {} was expected (line {})", what, line_));
    const auto v = parse_int(t);
    if (!v) return fail(Errc::invalid_argument, fmt::format("line {}: {} '{}' is not an integer", line_, what, t));
    return *v;
  }

  /// Reads count elements of element_size bytes, swapping to host order when the file's order differs.
  Result<std::string_view> block(std::size_t element_size, std::size_t count, bool file_little_endian,
                                 std::string_view what) {
    const std::size_t n = element_size * count;
    if (count != 0 && n / count != element_size) return fail(Errc::invalid_argument, "size overflow");
    if (remaining() < n) {
      return fail(Errc::io, fmt::format("file is truncated: {} needs {} bytes at offset {}, only {} remain", what, n,
                                        pos_, remaining()));
    }
    scratch_.assign(bytes_.data() + pos_, n);
    if (file_little_endian != host_is_little_endian()) byteswap_inplace(scratch_.data(), element_size, count);
    pos_ += n;
    return std::string_view(scratch_);
  }

 private:
  void advance() {
    if (bytes_[pos_] == '\n') ++line_;
    ++pos_;
  }

  std::string_view bytes_;
  std::size_t pos_ = 0;
  std::size_t line_ = 1;
  std::string scratch_;
};

template <class T>
T load(std::string_view block, std::size_t index) {
  T value;
  std::memcpy(&value, block.data() + index * sizeof(T), sizeof(T));
  return value;
}

}  // namespace ignav::io::detail
