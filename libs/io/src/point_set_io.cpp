// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/io/point_set_io.hpp"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <cmath>

#include "ignav/core/frames.hpp"
#include "json_util.hpp"
#include "text_util.hpp"

namespace ignav::io {
namespace {

using nlohmann::json;

// RAS <-> LPS: negate x and y (the fixed T_ras_lps).
Eigen::Vector3d flip_xy(const Eigen::Vector3d& p) { return T_ras_lps() * p; }

Result<Eigen::Vector3d> vector3(const json& value, std::string_view where) {
  if (!value.is_array() || value.size() != 3) {
    return fail(Errc::invalid_argument, fmt::format("{}: expected [x, y, z], got {}", where, value.dump().substr(0, 60)));
  }
  Eigen::Vector3d p;
  for (int d = 0; d < 3; ++d) {
    const json& c = value[static_cast<std::size_t>(d)];
    if (!c.is_number() || !std::isfinite(c.get<double>())) {
      return fail(Errc::invalid_argument, fmt::format("{}: coordinate {} is {}, expected a finite number", where, d, c.dump()));
    }
    p(d) = c.get<double>();
  }
  return p;
}

Result<std::vector<Markup>> parse_mrk_json(std::string_view text) {
  auto parsed = detail::parse_json(text);
  if (!parsed) return std::unexpected(parsed.error());
  json& doc = *parsed;
  if (!doc.is_object() || !doc.contains("markups") || !doc["markups"].is_array()) {
    return fail(Errc::invalid_argument, "not a Slicer markups file: no \"markups\" array");
  }
  if (doc.contains("@schema")) {
    const std::string schema = doc["@schema"].is_string() ? doc["@schema"].get<std::string>() : "";
    if (schema.find("markups-schema-v1.") == std::string::npos) {
      return fail(Errc::invalid_argument, fmt::format("unsupported markups schema '{}'; expected v1.x", schema));
    }
  }
  std::vector<Markup> out;
  for (std::size_t m = 0; m < doc["markups"].size(); ++m) {
    const json& node = doc["markups"][m];
    Markup markup;
    markup.type = node.value("type", "Fiducial");
    markup.name = node.value("name", "");
    const std::string system = node.value("coordinateSystem", "LPS");
    if (system != "LPS" && system != "RAS") {
      return fail(Errc::invalid_argument,
                  fmt::format("markups[{}].coordinateSystem is '{}', expected LPS or RAS", m, system));
    }
    const std::string units = node.value("coordinateUnits", "mm");
    if (units != "mm") {
      return fail(Errc::invalid_argument, fmt::format("markups[{}].coordinateUnits is '{}', expected mm", m, units));
    }
    if (node.contains("controlPoints")) {
      const json& points = node["controlPoints"];
      if (!points.is_array()) return fail(Errc::invalid_argument, fmt::format("markups[{}].controlPoints is not an array", m));
      for (std::size_t i = 0; i < points.size(); ++i) {
        const json& cp = points[i];
        ControlPoint point;
        point.label = cp.value("label", "");
        point.description = cp.value("description", "");
        const std::string status = cp.value("positionStatus", "defined");
        point.defined = status == "defined";
        if (cp.contains("position")) {
          auto p = vector3(cp["position"], fmt::format("markups[{}].controlPoints[{}].position", m, i));
          if (!p) return std::unexpected(p.error());
          point.p_lps_mm = system == "RAS" ? flip_xy(*p) : *p;
        } else if (point.defined) {
          return fail(Errc::invalid_argument, fmt::format("markups[{}].controlPoints[{}] is defined but has no position", m, i));
        }
        markup.points.push_back(std::move(point));
      }
    }
    out.push_back(std::move(markup));
  }
  return out;
}

std::string to_mrk_json(const std::vector<Markup>& markups, PatientFrame frame) {
  json doc;
  doc["@schema"] =
      "https://raw.githubusercontent.com/slicer/slicer/master/Modules/Loadable/Markups/Resources/Schema/"
      "markups-schema-v1.0.3.json#";
  doc["markups"] = json::array();
  for (const Markup& m : markups) {
    json node;
    node["type"] = m.type;
    if (!m.name.empty()) node["name"] = m.name;
    node["coordinateSystem"] = frame == PatientFrame::lps ? "LPS" : "RAS";
    node["coordinateUnits"] = "mm";
    node["locked"] = false;
    node["labelFormat"] = "%N-%d";
    node["controlPoints"] = json::array();
    for (std::size_t i = 0; i < m.points.size(); ++i) {
      const ControlPoint& cp = m.points[i];
      const Eigen::Vector3d p = frame == PatientFrame::lps ? cp.p_lps_mm : flip_xy(cp.p_lps_mm);
      json point{{"id", std::to_string(i + 1)},
                 {"label", cp.label},
                 {"description", cp.description},
                 {"associatedNodeID", ""},
                 {"position", {p.x(), p.y(), p.z()}},
                 {"orientation", {-1.0, -0.0, -0.0, -0.0, -1.0, -0.0, 0.0, 0.0, 1.0}},
                 {"selected", true},
                 {"locked", false},
                 {"visibility", true},
                 {"positionStatus", cp.defined ? "defined" : "undefined"}};
      node["controlPoints"].push_back(std::move(point));
    }
    node["measurements"] = json::array();
    doc["markups"].push_back(std::move(node));
  }
  return doc.dump(4) + "\n";
}

Result<std::vector<Markup>> parse_fcsv(std::string_view text) {
  PatientFrame frame = PatientFrame::ras;  // the legacy format's default
  Markup markup;
  std::size_t line_number = 0;
  for (const std::string_view raw : detail::split_lines(text)) {
    ++line_number;
    const std::string_view line = detail::trim(raw);
    if (line.empty()) continue;
    if (line.front() == '#') {
      const auto eq = line.find('=');
      if (line.find("CoordinateSystem") != std::string_view::npos && eq != std::string_view::npos) {
        const std::string_view v = detail::trim(line.substr(eq + 1));
        if (v == "LPS" || v == "1") frame = PatientFrame::lps;
        else if (v == "RAS" || v == "0") frame = PatientFrame::ras;
        else return fail(Errc::invalid_argument, fmt::format("line {}: unknown CoordinateSystem '{}'", line_number, v));
      }
      continue;
    }
    std::vector<std::string_view> cols;
    std::size_t start = 0;
    for (;;) {
      const auto comma = line.find(',', start);
      cols.push_back(line.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start));
      if (comma == std::string_view::npos) break;
      start = comma + 1;
    }
    if (cols.size() < 4) {
      return fail(Errc::invalid_argument,
                  fmt::format("line {}: expected id,x,y,z,...; got {} columns", line_number, cols.size()));
    }
    Eigen::Vector3d p;
    for (int d = 0; d < 3; ++d) {
      const auto v = detail::parse_double(cols[static_cast<std::size_t>(1 + d)]);
      if (!v) {
        return fail(Errc::invalid_argument, fmt::format("line {}: coordinate '{}' is not a finite number", line_number,
                                                        cols[static_cast<std::size_t>(1 + d)]));
      }
      p(d) = *v;
    }
    ControlPoint cp;
    cp.p_lps_mm = frame == PatientFrame::ras ? flip_xy(p) : p;
    cp.label = cols.size() > 11 ? std::string(cols[11]) : fmt::format("F-{}", markup.points.size() + 1);
    if (cols.size() > 12) cp.description = std::string(cols[12]);
    markup.points.push_back(std::move(cp));
  }
  return std::vector<Markup>{std::move(markup)};
}

std::string to_fcsv(const std::vector<Markup>& markups) {
  std::string out =
      "# Markups fiducial file version = 4.11\n# CoordinateSystem = RAS\n"
      "# columns = id,x,y,z,ow,ox,oy,oz,vis,sel,lock,label,desc,associatedNodeID\n";
  std::size_t id = 0;
  for (const Markup& m : markups) {
    for (const ControlPoint& cp : m.points) {
      if (!cp.defined) continue;
      const Eigen::Vector3d p = flip_xy(cp.p_lps_mm);
      out += fmt::format("vtkMRMLMarkupsFiducialNode_{},{},{},{},0,0,0,1,1,1,0,{},{},\n", id++,
                         detail::format_double(p.x()), detail::format_double(p.y()), detail::format_double(p.z()),
                         cp.label, cp.description);
    }
  }
  return out;
}

enum class PointFormat { mrk_json, fcsv, text };

std::optional<PointFormat> point_format(const std::filesystem::path& path) {
  const std::string s = detail::suffix(path);
  if (s == ".mrk.json" || s == ".json") return PointFormat::mrk_json;
  if (s == ".fcsv") return PointFormat::fcsv;
  if (s == ".txt" || s == ".xyz" || s == ".csv" || s == ".pts") return PointFormat::text;
  return std::nullopt;
}

}  // namespace

Result<std::vector<Eigen::Vector3d>> parse_xyz(std::string_view text) {
  std::vector<Eigen::Vector3d> points;
  std::optional<std::size_t> declared;
  std::size_t line_number = 0;
  bool first_data_line = true;
  for (const std::string_view raw : detail::split_lines(text)) {
    ++line_number;
    const std::string_view line = detail::trim(raw.substr(0, raw.find('#')));
    if (line.empty()) continue;
    auto numbers = detail::parse_numbers(line, line_number);
    if (!numbers) return std::unexpected(numbers.error());
    if (first_data_line && numbers->size() == 1) {
      const double n = numbers->front();
      if (n < 0 || n != std::floor(n)) {
        return fail(Errc::invalid_argument, fmt::format("line {}: point count {} is not a whole number", line_number, n));
      }
      declared = static_cast<std::size_t>(n);
      first_data_line = false;
      continue;
    }
    first_data_line = false;
    if (numbers->size() != 3) {
      return fail(Errc::invalid_argument,
                  fmt::format("line {}: expected 3 numbers (x y z), got {}", line_number, numbers->size()));
    }
    points.emplace_back((*numbers)[0], (*numbers)[1], (*numbers)[2]);
  }
  if (declared && *declared != points.size()) {
    return fail(Errc::invalid_argument,
                fmt::format("the first line says {} points but the file holds {}", *declared, points.size()));
  }
  return points;
}

bool is_point_set_file(const std::filesystem::path& path) { return point_format(path).has_value(); }

Result<std::vector<Markup>> read_markups(const std::filesystem::path& path) {
  const auto format = point_format(path);
  if (!format) {
    return fail(Errc::invalid_argument,
                fmt::format("{}: unknown point set extension '{}'; expected .mrk.json, .fcsv, .txt, .xyz, .csv or .pts",
                            path.string(), detail::suffix(path)));
  }
  auto text = detail::read_file(path);
  if (!text) return std::unexpected(text.error());
  Result<std::vector<Markup>> out = [&]() -> Result<std::vector<Markup>> {
    switch (*format) {
      case PointFormat::mrk_json:
        try {
          return parse_mrk_json(*text);
        } catch (const json::exception& e) {
          return fail(Errc::invalid_argument, fmt::format("unexpected markups content: {}", e.what()));
        }
      case PointFormat::fcsv: return parse_fcsv(*text);
      case PointFormat::text: {
        auto points = parse_xyz(*text);
        if (!points) return std::unexpected(points.error());
        Markup m;
        for (std::size_t i = 0; i < points->size(); ++i) m.points.push_back(ControlPoint{fmt::format("P-{}", i + 1), (*points)[i], true, ""});
        return std::vector<Markup>{std::move(m)};
      }
    }
    return fail(Errc::invalid_argument, "unknown format");
  }();
  if (!out) return fail(out.error(), path.string() + ": ");
  return out;
}

Result<std::vector<Eigen::Vector3d>> read_points(const std::filesystem::path& path) {
  auto markups = read_markups(path);
  if (!markups) return std::unexpected(markups.error());
  std::vector<Eigen::Vector3d> points;
  for (const Markup& m : *markups) {
    for (const ControlPoint& cp : m.points) {
      if (cp.defined) points.push_back(cp.p_lps_mm);
    }
  }
  return points;
}

Result<void> write_xyz(const std::filesystem::path& path, const std::vector<Eigen::Vector3d>& points) {
  std::string out = fmt::format("# x y z (mm), {} points\n", points.size());
  for (const auto& p : points) {
    if (!p.allFinite()) return fail(Errc::invalid_argument, "a point holds NaN or Inf");
    out += fmt::format("{} {} {}\n", detail::format_double(p.x()), detail::format_double(p.y()), detail::format_double(p.z()));
  }
  return detail::write_file(path, out);
}

Result<void> write_markups(const std::filesystem::path& path, const std::vector<Markup>& markups,
                           const MarkupsWriteOptions& options) {
  const auto format = point_format(path);
  if (!format) {
    return fail(Errc::invalid_argument, fmt::format("{}: cannot write point sets as '{}'", path.string(), detail::suffix(path)));
  }
  for (const Markup& m : markups) {
    for (const ControlPoint& cp : m.points) {
      if (!cp.p_lps_mm.allFinite()) return fail(Errc::invalid_argument, fmt::format("point '{}' holds NaN or Inf", cp.label));
    }
  }
  switch (*format) {
    case PointFormat::mrk_json: return detail::write_file(path, to_mrk_json(markups, options.coordinate_system));
    case PointFormat::fcsv: return detail::write_file(path, to_fcsv(markups));
    case PointFormat::text: {
      std::vector<Eigen::Vector3d> points;
      for (const Markup& m : markups) {
        for (const ControlPoint& cp : m.points) {
          if (cp.defined) points.push_back(cp.p_lps_mm);
        }
      }
      return write_xyz(path, points);
    }
  }
  return fail(Errc::invalid_argument, "unknown format");
}

}  // namespace ignav::io
