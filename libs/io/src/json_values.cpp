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

}  // namespace ignav::io
