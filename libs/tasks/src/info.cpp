// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/tasks/info.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "ignav/core/mesh.hpp"
#include "ignav/core/rigid.hpp"
#include "ignav/io/camera_io.hpp"
#include "ignav/io/file_kind.hpp"
#include "ignav/io/json_values.hpp"
#include "ignav/io/mesh_io.hpp"
#include "ignav/io/point_set_io.hpp"
#include "ignav/io/sequence_io.hpp"
#include "ignav/io/tool_io.hpp"
#include "ignav/io/transform_io.hpp"
#include "ignav/io/volume_io.hpp"

namespace ignav::tasks {
namespace {

using nlohmann::json;
using io::json_xyz;
using io::to_json_row_major;

Result<json> volume_info(const std::filesystem::path& path) {
  auto v = io::read_volume(path);
  if (!v) return std::unexpected(v.error());
  const auto [lo, hi] = std::minmax_element(v->voxels.begin(), v->voxels.end());
  json direction = json::array();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) direction.push_back(v->direction(r, c));
  }
  const Eigen::Vector3d far_corner = v->T_lps_ijk() * Eigen::Vector3d(double(v->dimensions[0] - 1),
                                                                      double(v->dimensions[1] - 1),
                                                                      double(v->dimensions[2] - 1));
  return json{{"kind", "volume"},
              {"dimensions", {v->dimensions[0], v->dimensions[1], v->dimensions[2]}},
              {"spacing_mm", json_xyz(v->spacing_mm)},
              {"origin_lps_mm", json_xyz(v->origin_lps_mm)},
              {"direction", direction},
              {"value_range", {*lo, *hi}},
              {"scalar_type", to_string(v->stored_type)},
              {"last_voxel_lps_mm", json_xyz(far_corner)}};
}

Result<json> mesh_info(const std::filesystem::path& path) {
  auto m = io::read_mesh(path);
  if (!m) return std::unexpected(m.error());
  const Bounds b = bounds(m->points);
  json arrays = json::array();
  for (const auto& s : m->point_scalars) arrays.push_back(s.name);
  return json{{"kind", "mesh"},           {"points", m->points.size()},
              {"cells", m->cell_count()}, {"triangles", m->triangles.size()},
              {"lines", m->lines.size()}, {"bounds_mm", {{"min", json_xyz(b.min)}, {"max", json_xyz(b.max)}}},
              {"area_mm2", surface_area_mm2(*m)}, {"has_normals", !m->normals.empty()},
              {"point_arrays", arrays}};
}

Result<json> points_info(const std::filesystem::path& path) {
  auto markups = io::read_markups(path);
  if (!markups) return std::unexpected(markups.error());
  json list = json::array();
  std::vector<Eigen::Vector3d> all;
  for (const auto& m : *markups) {
    json points = json::array();
    for (const auto& cp : m.points) {
      json p{{"label", cp.label}, {"defined", cp.defined}};
      if (cp.defined) {
        p["p_lps_mm"] = json_xyz(cp.p_lps_mm);
        all.push_back(cp.p_lps_mm);
      }
      points.push_back(std::move(p));
    }
    list.push_back({{"type", m.type}, {"name", m.name}, {"points", points}});
  }
  const Bounds b = bounds(all);
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (const auto& p : all) centroid += p / static_cast<double>(all.size());
  return json{{"kind", "points"},
              {"count", all.size()},
              {"markups", list},
              {"bounds_lps_mm", {{"min", json_xyz(b.min)}, {"max", json_xyz(b.max)}}},
              {"centroid_lps_mm", json_xyz(centroid)}};
}

Result<json> transforms_info(const std::filesystem::path& path) {
  auto matrices = io::read_matrices(path);
  if (!matrices) return std::unexpected(matrices.error());
  json list = json::array();
  for (const auto& T : *matrices) {
    const bool rigid = is_rigid(T, 1e-4);
    json entry{{"T", to_json_row_major(T)}, {"rigid", rigid}};
    if (rigid) {
      entry["rotation_deg"] = rotation_angle_rad(Eigen::Matrix3d(T.topLeftCorner<3, 3>())) * 180.0 / std::numbers::pi;
      entry["translation_mm"] = T.topRightCorner<3, 1>().norm();
    }
    list.push_back(std::move(entry));
  }
  return json{{"kind", "transforms"}, {"count", matrices->size()}, {"transforms", list}};
}

Result<json> recording_info(const std::filesystem::path& path) {
  auto s = io::read_sequence(path);
  if (!s) return std::unexpected(s.error());
  const double duration = s->frames.empty() ? 0.0 : s->frames.back().timestamp_s - s->frames.front().timestamp_s;
  json names = json::array();
  for (const auto& name : s->transform_names()) {
    std::size_t ok = 0;
    for (const auto& f : s->frames) {
      const auto it = f.transforms.find(name);
      ok += it != f.transforms.end() && it->second.status == ToolStatus::ok;
    }
    names.push_back({{"name", name}, {"frames_ok", ok}});
  }
  return json{{"kind", "recording"},
              {"frames", s->frames.size()},
              {"transforms", names},
              {"duration_s", duration},
              {"rate_hz", duration > 0 ? static_cast<double>(s->frames.size() - 1) / duration : 0.0},
              {"complete", s->complete},
              {"image_size", {s->images.width, s->images.height}}};
}

Result<json> camera_info(const std::filesystem::path& path) {
  auto c = io::read_camera_intrinsics(path);
  if (!c) return std::unexpected(c.error());
  json out{{"kind", "camera"},
           {"image_size", {c->image_width, c->image_height}},
           {"fx", c->K(0, 0)},
           {"fy", c->K(1, 1)},
           {"cx", c->K(0, 2)},
           {"cy", c->K(1, 2)},
           {"distortion", c->distortion},
           {"horizontal_fov_deg", 2.0 * std::atan(c->image_width / (2.0 * c->K(0, 0))) * 180.0 / std::numbers::pi}};
  if (c->rms_px) out["rms_px"] = *c->rms_px;
  return out;
}

Result<json> tools_info(const std::filesystem::path& path) {
  auto tools = io::read_tool_definitions(path);
  if (!tools) return std::unexpected(tools.error());
  json list = json::array();
  for (const auto& t : *tools) {
    json ids = json::array();
    for (const auto& m : t.markers) ids.push_back(m.id);
    json tool{{"name", t.name}, {"dictionary", t.dictionary}, {"marker_ids", ids}};
    if (t.p_tool_tip_mm) tool["tip_mm"] = json_xyz(*t.p_tool_tip_mm);
    list.push_back(std::move(tool));
  }
  return json{{"kind", "tools"}, {"tools", list}};
}

}  // namespace

Result<json> describe_file(const std::filesystem::path& path) {
  const auto kind = io::detect_kind(path);
  if (!kind) return std::unexpected(kind.error());
  switch (*kind) {
    case io::FileKind::volume: return volume_info(path);
    case io::FileKind::mesh: return mesh_info(path);
    case io::FileKind::points: return points_info(path);
    case io::FileKind::transforms: return transforms_info(path);
    case io::FileKind::recording: return recording_info(path);
    case io::FileKind::camera: return camera_info(path);
    case io::FileKind::tools: return tools_info(path);
  }
  return fail(Errc::invalid_argument, fmt::format("{}: a kind of file ignav does not describe", path.string()));
}

}  // namespace ignav::tasks
