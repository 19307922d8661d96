// SPDX-License-Identifier: BSD-3-Clause
#include "text_util.hpp"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <limits>
#include <bit>
#include <cctype>
#include <charconv>
#include <cmath>
#include <fstream>
#include <sstream>

#include <fmt/format.h>
#include <zlib.h>

namespace ignav::io::detail {

Result<std::string> read_file(const std::filesystem::path& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) return fail(Errc::not_found, fmt::format("{}: no such file", path.string()));
  if (std::filesystem::is_directory(path, ec)) {
    return fail(Errc::invalid_argument, fmt::format("{}: is a folder, expected a file", path.string()));
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) return fail(Errc::io, fmt::format("{}: cannot open for reading", path.string()));
  std::ostringstream buffer;
  buffer << in.rdbuf();
  if (in.bad()) return fail(Errc::io, fmt::format("{}: read error", path.string()));
  return std::move(buffer).str();
}

Result<std::string> read_prefix(const std::filesystem::path& path, std::size_t max_bytes) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) return fail(Errc::not_found, fmt::format("{}: no such file", path.string()));
  if (std::filesystem::is_directory(path, ec)) return fail(Errc::invalid_argument, fmt::format("{}: is a folder, expected a file", path.string()));
  std::ifstream in(path, std::ios::binary);
  if (!in) return fail(Errc::io, fmt::format("{}: cannot open for reading", path.string()));
  std::string out(max_bytes, '\0');
  in.read(out.data(), static_cast<std::streamsize>(max_bytes));
  if (in.bad()) return fail(Errc::io, fmt::format("{}: read error", path.string()));
  out.resize(static_cast<std::size_t>(in.gcount()));
  return out;
}

std::filesystem::path temporary_sibling(const std::filesystem::path& path) {
  static std::atomic<unsigned> counter{0};
  const auto name = fmt::format(".{}.{}-{}.partial", path.filename().string(), ::getpid(), counter++);
  return path.has_parent_path() ? path.parent_path() / name : std::filesystem::path(name);
}

Result<void> write_file(const std::filesystem::path& path, std::string_view bytes) {
  if (path.filename().empty()) return fail(Errc::invalid_argument, fmt::format("'{}' names a folder, not a file to write", path.string()));
  const auto partial = temporary_sibling(path);
  std::FILE* file = std::fopen(partial.string().c_str(), "wb");
  if (file == nullptr) return fail(Errc::io, fmt::format("{}: cannot open for writing: {}", path.string(), std::strerror(errno)));
  bool ok = std::fwrite(bytes.data(), 1, bytes.size(), file) == bytes.size();
  int error = ok ? 0 : errno;
  if (ok && std::fflush(file) != 0) {
    ok = false;
    error = errno;
  }
  if (ok && ::fsync(::fileno(file)) != 0 && errno != EINVAL) {  // EINVAL: a pipe or a special file, nothing to sync
    ok = false;
    error = errno;
  }
  if (std::fclose(file) != 0 && ok) {
    ok = false;
    error = errno;
  }
  std::error_code ec;
  if (!ok) {
    std::filesystem::remove(partial, ec);
    return fail(Errc::io, fmt::format("{}: writing {} bytes failed: {}; the file was not changed", path.string(), bytes.size(),
                                      std::strerror(error)));
  }
  return commit_partial(partial, path);
}

Result<void> commit_partial(const std::filesystem::path& partial, const std::filesystem::path& path) {
  std::error_code ec;
  std::filesystem::rename(partial, path, ec);
  if (ec) {
    std::filesystem::remove_all(partial, ec);
    return fail(Errc::io, fmt::format("{}: cannot put the written file in place: {}", path.string(), ec.message()));
  }
  return {};
}

std::string suffix(const std::filesystem::path& path) {
  std::string name = path.filename().string();
  std::transform(name.begin(), name.end(), name.begin(), [](unsigned char c) { return std::tolower(c); });
  for (const char* compound : {".nii.gz", ".igs.mha", ".igs.mhd", ".seq.mha", ".seq.nrrd", ".igs.nrrd", ".mrk.json"}) {
    const std::string_view c(compound);
    if (name.size() > c.size() && name.ends_with(c)) return std::string(c);
  }
  const auto dot = name.rfind('.');
  return dot == std::string::npos || dot == 0 ? std::string() : name.substr(dot);
}

std::string_view trim(std::string_view s) {
  const auto first = s.find_first_not_of(" \t\r\n\f\v");
  if (first == std::string_view::npos) return {};
  const auto last = s.find_last_not_of(" \t\r\n\f\v");
  return s.substr(first, last - first + 1);
}

bool iequals(std::string_view a, std::string_view b) {
  return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin(), [](char x, char y) {
           return std::tolower(static_cast<unsigned char>(x)) == std::tolower(static_cast<unsigned char>(y));
         });
}

std::vector<std::string_view> split_lines(std::string_view text) {
  std::vector<std::string_view> lines;
  std::size_t start = 0;
  while (start <= text.size()) {
    const auto end = text.find('\n', start);
    std::string_view line = text.substr(start, end == std::string_view::npos ? std::string_view::npos : end - start);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    lines.push_back(line);
    if (end == std::string_view::npos) break;
    start = end + 1;
  }
  if (!lines.empty() && lines.back().empty()) lines.pop_back();
  return lines;
}

std::optional<double> parse_double(std::string_view token) {
  token = trim(token);
  if (!token.empty() && token.front() == '+') token.remove_prefix(1);
  double value = 0;
  const auto [ptr, ec] = std::from_chars(token.data(), token.data() + token.size(), value);
  if (ec != std::errc() || ptr != token.data() + token.size() || token.empty() || !std::isfinite(value)) {
    return std::nullopt;
  }
  return value;
}

std::optional<long long> parse_int(std::string_view token) {
  token = trim(token);
  if (!token.empty() && token.front() == '+') token.remove_prefix(1);
  long long value = 0;
  const auto [ptr, ec] = std::from_chars(token.data(), token.data() + token.size(), value);
  if (ec != std::errc() || ptr != token.data() + token.size() || token.empty()) return std::nullopt;
  return value;
}

Result<std::vector<double>> parse_numbers(std::string_view text, std::size_t first_line) {
  std::vector<double> out;
  std::size_t line = first_line;
  std::size_t i = 0;
  while (i < text.size()) {
    const char c = text[i];
    if (c == '\n') ++line;
    if (std::isspace(static_cast<unsigned char>(c)) != 0 || c == ',') {
      ++i;
      continue;
    }
    std::size_t j = i;
    while (j < text.size() && std::isspace(static_cast<unsigned char>(text[j])) == 0 && text[j] != ',') ++j;
    const std::string_view token = text.substr(i, j - i);
    const auto value = parse_double(token);
    if (!value) {
      return fail(Errc::invalid_argument,
                  fmt::format("line {}: '{}' is not a finite number", line, token.substr(0, 40)));
    }
    out.push_back(*value);
    i = j;
  }
  return out;
}

bool host_is_little_endian() { return std::endian::native == std::endian::little; }

void byteswap_inplace(char* data, std::size_t element_size, std::size_t count) {
  if (element_size <= 1) return;
  for (std::size_t i = 0; i < count; ++i) std::reverse(data + i * element_size, data + (i + 1) * element_size);
}

Result<Inflated> inflate_all(std::string_view compressed, std::size_t keep_bytes) {
  z_stream zs{};
  // 15 + 32: accept both gzip and zlib headers.
  if (inflateInit2(&zs, 15 + 32) != Z_OK) return fail(Errc::io, "zlib: inflateInit failed");
  zs.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(compressed.data()));
  Inflated out;
  std::size_t left = compressed.size();
  char chunk[1 << 16];
  int status = Z_OK;
  while (true) {
    if (zs.avail_in == 0 && left > 0) {  // zlib counts in 32 bits: feed a large buffer in pieces
      zs.avail_in = static_cast<uInt>(std::min<std::size_t>(left, 1u << 30));
      left -= zs.avail_in;
    }
    zs.next_out = reinterpret_cast<Bytef*>(chunk);
    zs.avail_out = sizeof(chunk);
    status = inflate(&zs, Z_NO_FLUSH);
    const std::size_t produced = sizeof(chunk) - zs.avail_out;
    if (out.bytes.size() < keep_bytes) out.bytes.append(chunk, std::min(produced, keep_bytes - out.bytes.size()));
    out.size += produced;
    if (status == Z_STREAM_END) {
      // gzip allows several members one after the other (pigz, cat a.gz b.gz); zlib streams do not.
      const std::size_t rest = zs.avail_in + left;
      if (rest >= 2 && static_cast<unsigned char>(zs.next_in[0]) == 0x1f && static_cast<unsigned char>(zs.next_in[1]) == 0x8b) {
        if (inflateReset(&zs) != Z_OK) break;
        status = Z_OK;
        continue;
      }
      break;
    }
    if (status != Z_OK) break;
    if (zs.avail_in == 0 && left == 0 && zs.avail_out != 0) {  // all input used, and zlib wants more
      status = Z_BUF_ERROR;
      break;
    }
  }
  const char* why = status == Z_BUF_ERROR ? "it ends before the compressed stream does (truncated)"
                    : status == Z_DATA_ERROR ? (zs.msg ? zs.msg : "corrupt data")
                                             : nullptr;
  const std::string detail = why ? why : (zs.msg ? zs.msg : fmt::format("zlib status {}", status));
  inflateEnd(&zs);
  if (status != Z_STREAM_END)
    return fail(Errc::io, fmt::format("the compressed data is corrupt or truncated: {} ({} bytes came out)", detail, out.size));
  return out;
}

Result<std::string> gunzip(std::string_view compressed) {
  auto all = inflate_all(compressed, std::numeric_limits<std::size_t>::max());
  if (!all) return std::unexpected(all.error());
  return std::move(all->bytes);
}

Result<std::string> gzip(std::string_view raw) {
  z_stream zs{};
  if (deflateInit2(&zs, 6, Z_DEFLATED, 15 + 16, 8, Z_DEFAULT_STRATEGY) != Z_OK) {
    return fail(Errc::io, "zlib: deflateInit failed");
  }
  zs.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(raw.data()));
  zs.avail_in = static_cast<uInt>(raw.size());
  std::string out;
  char chunk[1 << 16];
  int status = Z_OK;
  do {
    zs.next_out = reinterpret_cast<Bytef*>(chunk);
    zs.avail_out = sizeof(chunk);
    status = deflate(&zs, Z_FINISH);
    out.append(chunk, sizeof(chunk) - zs.avail_out);
  } while (status == Z_OK);
  deflateEnd(&zs);
  if (status != Z_STREAM_END) return fail(Errc::io, "zlib: deflate failed");
  return out;
}

std::string format_double(double value) {
  // Shortest representation that reads back exactly.
  char buffer[64];
  const auto [ptr, ec] = std::to_chars(buffer, buffer + sizeof(buffer), value);
  return ec == std::errc() ? std::string(buffer, ptr) : fmt::format("{}", value);
}

}  // namespace ignav::io::detail
