// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/io/json_values.hpp"

#include <fstream>

#include <fmt/format.h>

namespace ignav::io {

nlohmann::json json_xyz(const Eigen::Vector3d& p) { return nlohmann::json::array({p.x(), p.y(), p.z()}); }

nlohmann::json to_json_row_major(const Eigen::Matrix4d& T) {
  nlohmann::json out = nlohmann::json::array();
  for (int i = 0; i < 16; ++i) out.push_back(T(i / 4, i % 4));
  return out;
}

Result<void> write_json_file(const std::filesystem::path& path, const nlohmann::json& doc) {
  std::ofstream out(path);
  out << doc.dump(2) << "\n";
  out.close();
  if (!out) return fail(Errc::io, fmt::format("{}: cannot write", path.string()));
  return {};
}

Result<nlohmann::json> read_json_file(const std::filesystem::path& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) return fail(Errc::not_found, fmt::format("{}: no such file", path.string()));
  const auto size = std::filesystem::file_size(path, ec);
  if (ec || size > (std::uintmax_t{64} << 20)) return fail(Errc::invalid_argument, fmt::format("{}: not a JSON file of at most 64 MiB", path.string()));
  std::ifstream in(path, std::ios::binary);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (!in && !in.eof()) return fail(Errc::io, fmt::format("{}: cannot read", path.string()));
  try {
    return nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    return fail(Errc::io, fmt::format("{}: not valid JSON ({})", path.string(), e.what()));
  }
}

}  // namespace ignav::io
