// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/io/tool_io.hpp"

#include <cmath>
#include <optional>
#include <set>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "ignav/core/rigid.hpp"
#include "json_util.hpp"
#include "text_util.hpp"

namespace ignav::io {
namespace {

using nlohmann::json;

constexpr double kMaxMarkerSizeMm = 2000;  // a printed marker larger than a poster is a typo

Result<ToolDefinition> parse_tool(const json& obj, std::string_view where) {
  if (!obj.is_object()) return fail(Errc::invalid_argument, fmt::format("{}: expected an object", where));
  ToolDefinition tool;
  for (const auto& [key, value] : obj.items()) {
    if (key != "name" && key != "dictionary" && key != "markers" && key != "tip_mm" && key != "description" && key != "hotspots") {
      return fail(Errc::invalid_argument,
                  fmt::format("{}: unknown key '{}' (expected name, dictionary, markers, tip_mm, hotspots, description)", where, key));
    }
  }
  if (!obj.contains("name") || !obj["name"].is_string() || obj["name"].get<std::string>().empty()) {
    return fail(Errc::invalid_argument, fmt::format("{}: \"name\" must be a non-empty string", where));
  }
  tool.name = obj["name"].get<std::string>();
  const std::string here = fmt::format("tool '{}'", tool.name);
  if (!obj.contains("dictionary") || !obj["dictionary"].is_string()) {
    return fail(Errc::invalid_argument, fmt::format("{}: \"dictionary\" must name an OpenCV dictionary", here));
  }
  tool.dictionary = obj["dictionary"].get<std::string>();
  const auto ids = dictionary_size(tool.dictionary);
  if (!ids) return fail(Errc::invalid_argument, fmt::format("{}: unknown dictionary '{}'", here, tool.dictionary));
  if (!obj.contains("markers") || !obj["markers"].is_array() || obj["markers"].empty()) {
    return fail(Errc::invalid_argument, fmt::format("{}: \"markers\" must be a non-empty array", here));
  }
  std::set<int> seen;
  std::optional<std::string> unposed;  // the marker without T_tool_marker, if one
  for (std::size_t i = 0; i < obj["markers"].size(); ++i) {
    const json& m = obj["markers"][i];
    const std::string at = fmt::format("{} marker {}", here, i);
    if (!m.is_object()) return fail(Errc::invalid_argument, fmt::format("{}: expected an object", at));
    for (const auto& [key, value] : m.items()) {
      if (key != "id" && key != "size_mm" && key != "T_tool_marker") {
        return fail(Errc::invalid_argument, fmt::format("{}: unknown key '{}' (expected id, size_mm, T_tool_marker)", at, key));
      }
    }
    MarkerDefinition marker;
    if (!m.contains("id") || !m["id"].is_number_integer()) return fail(Errc::invalid_argument, fmt::format("{}: \"id\" must be an integer", at));
    const auto id = m["id"].get<long long>();  // a value past int64 wraps negative, and is refused with the rest
    if (id < 0 || id >= *ids) {
      return fail(Errc::invalid_argument, fmt::format("{}: id {} is outside {} (0..{})", at, m["id"].dump(), tool.dictionary, *ids - 1));
    }
    marker.id = static_cast<int>(id);
    if (!seen.insert(marker.id).second) return fail(Errc::invalid_argument, fmt::format("{}: id {} is used twice", at, marker.id));
    if (!m.contains("size_mm") || !m["size_mm"].is_number() || !(m["size_mm"].get<double>() > 0) ||
        !(m["size_mm"].get<double>() <= kMaxMarkerSizeMm)) {
      return fail(Errc::invalid_argument, fmt::format("{}: \"size_mm\" (the printed marker's side) must be a number above 0 and at most {:g} mm, "
                                                      "got {}",
                                                      at, kMaxMarkerSizeMm, m.contains("size_mm") ? m["size_mm"].dump() : "none"));
    }
    marker.size_mm = m["size_mm"].get<double>();
    if (!m.contains("T_tool_marker")) {
      // One marker may be the tool's frame itself (the identity); two cannot both be.
      if (unposed)
        return fail(Errc::invalid_argument, fmt::format("{} (id {}): \"T_tool_marker\" is missing, and {} has none either: at most one marker of a "
                                                        "tool may leave it out (that marker is then the tool's frame); give the pose of the "
                                                        "others in it (16 numbers, row-major)",
                                                        at, marker.id, *unposed));
      unposed = fmt::format("{} (id {})", at, marker.id);
    }
    if (m.contains("T_tool_marker")) {
      const json& t = m["T_tool_marker"];
      if (!t.is_array() || t.size() != 16) {
        return fail(Errc::invalid_argument, fmt::format("{}: T_tool_marker must be 16 numbers (row-major)", at));
      }
      Eigen::Matrix4d T;
      for (int k = 0; k < 16; ++k) {
        const json& v = t[static_cast<std::size_t>(k)];
        if (!v.is_number()) return fail(Errc::invalid_argument, fmt::format("{}: T_tool_marker[{}] is not a number", at, k));
        T(k / 4, k % 4) = v.get<double>();
      }
      auto rigid = to_rigid(T);
      if (!rigid) return fail(rigid.error(), at + ": T_tool_marker: ");
      marker.T_tool_marker = *rigid;
    }
    tool.markers.push_back(marker);
  }

  if (obj.contains("tip_mm")) {
    const json& t = obj["tip_mm"];
    if (!t.is_array() || t.size() != 3 || !t[0].is_number() || !t[1].is_number() || !t[2].is_number()) {
      return fail(Errc::invalid_argument, fmt::format("{}: tip_mm must be [x, y, z]", here));
    }
    tool.p_tool_tip_mm = Eigen::Vector3d(t[0].get<double>(), t[1].get<double>(), t[2].get<double>());
    if (!tool.p_tool_tip_mm->allFinite()) return fail(Errc::invalid_argument, fmt::format("{}: tip_mm is NaN or Inf", here));
  }
  if (obj.contains("hotspots")) {
    const json& list = obj["hotspots"];
    if (!list.is_array()) return fail(Errc::invalid_argument, fmt::format("{}: hotspots must be a list", here));
    for (std::size_t i = 0; i < list.size(); ++i) {
      const json& h = list[i];
      const std::string at = fmt::format("{} hotspot {}", here, i);
      if (!h.is_object()) return fail(Errc::invalid_argument, fmt::format("{}: expected an object", at));
      for (const auto& [key, value] : h.items())
        if (key != "name" && key != "action" && key != "p_tool_mm" && key != "radius_mm")
          return fail(Errc::invalid_argument, fmt::format("{}: unknown key '{}' (expected name, action, p_tool_mm, radius_mm)", at, key));
      HotspotDefinition d;
      if (!h.contains("name") || !h["name"].is_string() || h["name"].get<std::string>().empty())
        return fail(Errc::invalid_argument, fmt::format("{}: \"name\" must be a non-empty string", at));
      d.name = h["name"].get<std::string>();
      if (!h.contains("action") || !h["action"].is_string() || h["action"].get<std::string>().empty())
        return fail(Errc::invalid_argument, fmt::format("{} ('{}'): \"action\" must be a non-empty string", at, d.name));
      d.action = h["action"].get<std::string>();
      const json& p = h.contains("p_tool_mm") ? h["p_tool_mm"] : json();
      if (!p.is_array() || p.size() != 3 || !p[0].is_number() || !p[1].is_number() || !p[2].is_number())
        return fail(Errc::invalid_argument, fmt::format("{} ('{}'): p_tool_mm must be [x, y, z]", at, d.name));
      d.p_tool_mm = Eigen::Vector3d(p[0].get<double>(), p[1].get<double>(), p[2].get<double>());
      if (!d.p_tool_mm.allFinite()) return fail(Errc::invalid_argument, fmt::format("{} ('{}'): p_tool_mm is NaN or Inf", at, d.name));
      if (h.contains("radius_mm")) {
        if (!h["radius_mm"].is_number() || !(h["radius_mm"].get<double>() > 0) || !std::isfinite(h["radius_mm"].get<double>()))
          return fail(Errc::invalid_argument, fmt::format("{} ('{}'): radius_mm must be a positive number", at, d.name));
        d.radius_mm = h["radius_mm"].get<double>();
      }
      for (const auto& other : tool.hotspots)
        if (other.name == d.name) return fail(Errc::invalid_argument, fmt::format("{}: two hotspots are named '{}'", here, d.name));
      tool.hotspots.push_back(std::move(d));
    }
  }
  return tool;
}

}  // namespace

std::optional<int> dictionary_size(std::string_view name) {
  struct Entry {
    std::string_view name;
    int size;
  };
  static constexpr Entry kDictionaries[] = {
      {"DICT_4X4_50", 50},         {"DICT_4X4_100", 100},         {"DICT_4X4_250", 250},
      {"DICT_4X4_1000", 1000},     {"DICT_5X5_50", 50},           {"DICT_5X5_100", 100},
      {"DICT_5X5_250", 250},       {"DICT_5X5_1000", 1000},       {"DICT_6X6_50", 50},
      {"DICT_6X6_100", 100},       {"DICT_6X6_250", 250},         {"DICT_6X6_1000", 1000},
      {"DICT_7X7_50", 50},         {"DICT_7X7_100", 100},         {"DICT_7X7_250", 250},
      {"DICT_7X7_1000", 1000},     {"DICT_ARUCO_ORIGINAL", 1024}, {"DICT_APRILTAG_16h5", 30},
      {"DICT_APRILTAG_25h9", 35},  {"DICT_APRILTAG_36h10", 2320}, {"DICT_APRILTAG_36h11", 587},
  };
  for (const Entry& e : kDictionaries) {
    if (e.name == name) return e.size;
  }
  return std::nullopt;
}

Result<std::vector<ToolDefinition>> parse_tool_definitions(std::string_view json_text) {
  auto parsed = detail::parse_json(json_text);
  if (!parsed) return std::unexpected(parsed.error());
  json& doc = *parsed;
  std::vector<ToolDefinition> tools;
  if (doc.is_object() && doc.contains("tools")) {
    for (const auto& [key, value] : doc.items()) {
      if (key != "tools") return fail(Errc::invalid_argument, fmt::format("unknown top-level key '{}'", key));
    }
    if (!doc["tools"].is_array()) return fail(Errc::invalid_argument, "\"tools\" must be an array");
    for (std::size_t i = 0; i < doc["tools"].size(); ++i) {
      auto t = parse_tool(doc["tools"][i], fmt::format("tools[{}]", i));
      if (!t) return std::unexpected(t.error());
      tools.push_back(std::move(*t));
    }
  } else {
    auto t = parse_tool(doc, "tool");
    if (!t) return std::unexpected(t.error());
    tools.push_back(std::move(*t));
  }
  std::set<std::string> names;
  for (const auto& t : tools) {
    if (!names.insert(t.name).second) return fail(Errc::invalid_argument, fmt::format("tool name '{}' is used twice", t.name));
  }
  return tools;
}

Result<std::vector<ToolDefinition>> read_tool_definitions(const std::filesystem::path& path) {
  auto text = detail::read_file(path);
  if (!text) return std::unexpected(text.error());
  auto tools = parse_tool_definitions(*text);
  if (!tools) return fail(tools.error(), path.string() + ": ");
  return tools;
}

Result<void> write_tool_definitions(const std::filesystem::path& path, const std::vector<ToolDefinition>& tools) {
  json doc;
  doc["tools"] = json::array();
  for (const ToolDefinition& t : tools) {
    json tool{{"name", t.name}, {"dictionary", t.dictionary}, {"markers", json::array()}};
    for (const MarkerDefinition& m : t.markers) {
      std::vector<double> T(16);
      for (int k = 0; k < 16; ++k) T[static_cast<std::size_t>(k)] = m.T_tool_marker.matrix()(k / 4, k % 4);
      tool["markers"].push_back({{"id", m.id}, {"size_mm", m.size_mm}, {"T_tool_marker", T}});
    }
    if (t.p_tool_tip_mm) tool["tip_mm"] = {t.p_tool_tip_mm->x(), t.p_tool_tip_mm->y(), t.p_tool_tip_mm->z()};
    for (const HotspotDefinition& h : t.hotspots)
      tool["hotspots"].push_back({{"name", h.name}, {"action", h.action}, {"p_tool_mm", {h.p_tool_mm.x(), h.p_tool_mm.y(), h.p_tool_mm.z()}}, {"radius_mm", h.radius_mm}});
    doc["tools"].push_back(std::move(tool));
  }
  // Round trip through the parser so that what is written is what would be accepted.
  const std::string text = doc.dump(2) + "\n";
  if (auto ok = parse_tool_definitions(text); !ok) return std::unexpected(ok.error());
  return detail::write_file(path, text);
}

}  // namespace ignav::io
