// SPDX-License-Identifier: BSD-3-Clause
// Helpers shared by the readers in io (not installed).
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "ignav/core/result.hpp"

namespace ignav::io::detail {

/// The whole file as bytes; not_found or io with the path in the message.
[[nodiscard]] Result<std::string> read_file(const std::filesystem::path& path);
/// At most the first max_bytes of the file (a header), with read_file's errors.
[[nodiscard]] Result<std::string> read_prefix(const std::filesystem::path& path, std::size_t max_bytes);
/// Writes the bytes to a temporary file beside path and renames it over path when it is whole and
/// synced: a write cut short (a full disk, a file size limit) leaves the old file, or none, never a
/// partial one. io error naming the path and the system's reason.
[[nodiscard]] Result<void> write_file(const std::filesystem::path& path, std::string_view bytes);
/// A name beside path, in the same folder (so a rename is atomic), for writing before committing.
[[nodiscard]] std::filesystem::path temporary_sibling(const std::filesystem::path& path);
/// Renames partial over path; removes partial when it cannot.
[[nodiscard]] Result<void> commit_partial(const std::filesystem::path& partial, const std::filesystem::path& path);

/// Lower-case file suffix including compound ones: ".nii.gz", ".igs.mha", ".seq.nrrd", ".mrk.json".
[[nodiscard]] std::string suffix(const std::filesystem::path& path);

[[nodiscard]] std::string_view trim(std::string_view s);
[[nodiscard]] bool iequals(std::string_view a, std::string_view b);
[[nodiscard]] std::vector<std::string_view> split_lines(std::string_view text);

/// One finite double from the whole token; nullopt for anything else (including NaN and Inf).
[[nodiscard]] std::optional<double> parse_double(std::string_view token);
[[nodiscard]] std::optional<long long> parse_int(std::string_view token);

/// Every number in text, separated by whitespace and/or commas. The error names the first token that
/// is not a finite number and its line (1-based) counted from first_line.
[[nodiscard]] Result<std::vector<double>> parse_numbers(std::string_view text, std::size_t first_line = 1);

/// Little helpers for binary formats.
[[nodiscard]] bool host_is_little_endian();
void byteswap_inplace(char* data, std::size_t element_size, std::size_t count);

/// gzip/zlib inflate of a whole buffer (for NRRD "encoding: gzip").
[[nodiscard]] Result<std::string> gunzip(std::string_view compressed);
/// Inflates all of a gzip (one member or several) or zlib stream, keeping its first keep_bytes and
/// counting the rest: io error when the stream is corrupt or ends early.
struct Inflated {
  std::string bytes;      ///< the first keep_bytes that came out
  std::uint64_t size = 0;  ///< all that came out
};
[[nodiscard]] Result<Inflated> inflate_all(std::string_view compressed, std::size_t keep_bytes);
[[nodiscard]] Result<std::string> gzip(std::string_view raw);

/// "%.17g"-style shortest exact text of a double.
[[nodiscard]] std::string format_double(double value);

}  // namespace ignav::io::detail
