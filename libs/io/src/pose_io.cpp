// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/io/pose_io.hpp"

#include <fstream>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <nlohmann/json.hpp>

#include "ignav/core/frame_graph.hpp"
#include "ignav/core/rigid.hpp"
#include "ignav/io/file_kind.hpp"
#include "ignav/io/sequence_io.hpp"
#include "ignav/io/transform_io.hpp"

namespace ignav::io {

Result<LoadedPoses> load_poses(const std::filesystem::path& path, const std::string& transform, std::string_view option) {
  auto kind = detect_kind(path);
  if (!kind) return std::unexpected(kind.error());
  LoadedPoses out;
  if (*kind == FileKind::recording) {
    auto sequence = read_sequence(path);
    if (!sequence) return std::unexpected(sequence.error());
    const auto names = sequence->transform_names();
    out.transform = transform;
    if (out.transform.empty()) {
      if (names.size() != 1) {
        return fail(Errc::invalid_argument, fmt::format("{} holds {} transforms ({}); say which with {}, e.g. "
                                                        "{} StylusToReference",
                                                        path.string(), names.size(), fmt::join(names, ", "), option, option));
      }
      out.transform = names.front();
    }
    const auto wanted = parse_wire_name(out.transform);
    if (!wanted) return fail(Errc::invalid_argument, fmt::format("{} '{}' is not a wire name like StylusToReference", option, out.transform));
    for (const auto& frame : sequence->frames) {
      FrameGraph graph;
      for (const auto& [name, t] : frame.transforms) {
        if (t.status != ToolStatus::ok) continue;
        auto rigid = to_rigid(t.T);
        if (!rigid) continue;
        (void)graph.set(name, *rigid);
      }
      auto found = graph.get(out.transform);
      if (!found) {
        ++out.skipped;
        continue;
      }
      out.poses.push_back(found->T_to_from);
      out.timestamps_s.push_back(frame.timestamp_s);
    }
    if (out.poses.empty()) {
      return fail(Errc::not_found, fmt::format("{}: no frame gives {} (transforms recorded: {})", path.string(), out.transform,
                                               fmt::join(names, ", ")));
    }
    return out;
  }
  if (*kind != FileKind::transforms) {
    return fail(Errc::invalid_argument, fmt::format("{} holds {}, not poses (4x4 matrices or a PLUS recording)", path.string(),
                                                    to_string(*kind)));
  }
  if (!transform.empty()) return fail(Errc::invalid_argument, fmt::format("{} applies to a PLUS recording, not to a matrix file", option));
  auto matrices = read_matrices(path);
  if (!matrices) return std::unexpected(matrices.error());
  for (std::size_t i = 0; i < matrices->size(); ++i) {
    auto rigid = to_rigid((*matrices)[i]);
    if (!rigid) return fail(Errc::invalid_argument, fmt::format("{}: matrix {}: {}", path.string(), i, rigid.error().message));
    out.poses.push_back(*rigid);
    out.timestamps_s.push_back(static_cast<double>(i));
  }
  return out;
}

Result<Rigid3> read_rigid_file(const std::filesystem::path& path, std::string_view what) {
  auto m = read_matrices(path);
  if (!m) return std::unexpected(m.error());
  if (m->size() != 1) return fail(Errc::invalid_argument, fmt::format("{} {}: {} matrices, expected one 4x4", what, path.string(), m->size()));
  auto rigid = to_rigid(m->front());
  if (!rigid) return fail(Errc::invalid_argument, fmt::format("{} {}: {}", what, path.string(), rigid.error().message));
  return *rigid;
}

Result<Eigen::Vector3d> read_tip(const std::filesystem::path& path) {
  if (path.extension() == ".json") {
    std::ifstream in(path);
    if (!in) return fail(Errc::not_found, fmt::format("{}: cannot open", path.string()));
    nlohmann::json doc = nlohmann::json::parse(in, nullptr, false);
    if (doc.is_discarded()) return fail(Errc::invalid_argument, fmt::format("{}: not JSON", path.string()));
    const nlohmann::json* p = doc.contains("p_tool_tip_mm") ? &doc["p_tool_tip_mm"] : nullptr;
    if (p == nullptr || !p->is_array() || p->size() != 3 || !(*p)[0].is_number() || !(*p)[1].is_number() || !(*p)[2].is_number()) {
      return fail(Errc::invalid_argument, fmt::format("{}: no p_tool_tip_mm [x, y, z] (write it with ignav calibrate pivot -o tip.json)",
                                                      path.string()));
    }
    return Eigen::Vector3d((*p)[0].get<double>(), (*p)[1].get<double>(), (*p)[2].get<double>());
  }
  auto matrices = read_matrices(path);
  if (!matrices) return std::unexpected(matrices.error());
  if (matrices->size() != 1) {
    return fail(Errc::invalid_argument, fmt::format("{}: {} matrices; the tip is one 4x4 StylusTipToStylus", path.string(), matrices->size()));
  }
  return Eigen::Vector3d(matrices->front().block<3, 1>(0, 3));
}

}  // namespace ignav::io
