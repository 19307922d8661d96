// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/io/camera_io.hpp"

#include <cmath>
#include <map>
#include <string>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "json_util.hpp"
#include "text_util.hpp"

namespace ignav::io {
namespace {

using nlohmann::json;

struct MatrixField {
  int rows = 0;
  int cols = 0;
  std::vector<double> data;
};

Result<void> validate(const CameraIntrinsics& c) {
  if (c.image_width <= 0 || c.image_height <= 0) {
    return fail(Errc::invalid_argument,
                fmt::format("image size {}x{} px must be positive", c.image_width, c.image_height));
  }
  if (!c.K.allFinite() || c.K(0, 0) <= 0 || c.K(1, 1) <= 0 || c.K(1, 0) != 0 || c.K(2, 0) != 0 || c.K(2, 1) != 0 ||
      c.K(2, 2) != 1) {
    return fail(Errc::invalid_argument,
                fmt::format("camera_matrix [{} {} {}; {} {} {}; {} {} {}] is not fx s cx; 0 fy cy; 0 0 1 with fx, fy > 0",
                            c.K(0, 0), c.K(0, 1), c.K(0, 2), c.K(1, 0), c.K(1, 1), c.K(1, 2), c.K(2, 0), c.K(2, 1),
                            c.K(2, 2)));
  }
  const std::size_t n = c.distortion.size();
  if (n != 0 && n != 4 && n != 5 && n != 8 && n != 12 && n != 14) {
    return fail(Errc::invalid_argument,
                fmt::format("{} distortion coefficients; OpenCV uses 4, 5, 8, 12 or 14", n));
  }
  for (double d : c.distortion) {
    if (!std::isfinite(d)) return fail(Errc::invalid_argument, "a distortion coefficient is NaN or Inf");
  }
  return {};
}

Result<CameraIntrinsics> assemble(std::optional<double> width, std::optional<double> height,
                                  const std::map<std::string, MatrixField>& matrices, std::optional<double> rms) {
  if (!width || !height) return fail(Errc::invalid_argument, "image_width or image_height is missing");
  const auto k = matrices.find("camera_matrix");
  if (k == matrices.end()) return fail(Errc::invalid_argument, "camera_matrix is missing");
  if (k->second.rows != 3 || k->second.cols != 3 || k->second.data.size() != 9) {
    return fail(Errc::invalid_argument, fmt::format("camera_matrix is {}x{} with {} values, expected 3x3", k->second.rows,
                                                    k->second.cols, k->second.data.size()));
  }
  for (const double size : {*width, *height})
    if (!(size >= 1 && size <= 100000 && size == std::floor(size)))
      return fail(Errc::invalid_argument, fmt::format("image size {}x{} px: expected whole numbers from 1 to 100000", *width, *height));
  CameraIntrinsics c;
  c.image_width = static_cast<int>(*width);
  c.image_height = static_cast<int>(*height);
  for (int i = 0; i < 9; ++i) c.K(i / 3, i % 3) = k->second.data[static_cast<std::size_t>(i)];
  // Without distortion OpenCV's projections would fail later, far from the file; a lens without
  // distortion is written as zeros, so a missing or empty field is refused here.
  const auto d = matrices.find("distortion_coefficients");
  if (d == matrices.end() || d->second.data.empty())
    return fail(Errc::invalid_argument, "distortion_coefficients is missing or empty: expected 4, 5, 8, 12 or 14 numbers (for a lens "
                                        "without distortion, five zeros: data: [0, 0, 0, 0, 0])");
  {
    if (static_cast<std::size_t>(d->second.rows * d->second.cols) != d->second.data.size()) {
      return fail(Errc::invalid_argument, fmt::format("distortion_coefficients is {}x{} but has {} values", d->second.rows,
                                                      d->second.cols, d->second.data.size()));
    }
    c.distortion = d->second.data;
  }
  c.rms_px = rms;
  if (auto ok = validate(c); !ok) return std::unexpected(ok.error());
  return c;
}

Result<CameraIntrinsics> parse_json(std::string_view text) {
  auto parsed = detail::parse_json(text);
  if (!parsed) return std::unexpected(parsed.error());
  json& doc = *parsed;
  if (!doc.is_object()) return fail(Errc::invalid_argument, "expected a JSON object");
  const auto number = [&](const char* key) -> std::optional<double> {
    if (doc.contains(key) && doc[key].is_number()) return doc[key].get<double>();
    return std::nullopt;
  };
  std::map<std::string, MatrixField> matrices;
  for (const char* key : {"camera_matrix", "distortion_coefficients"}) {
    if (!doc.contains(key)) continue;
    const json& m = doc[key];
    if (!m.is_object() || !m.contains("data") || !m["data"].is_array() || !m.value("rows", json()).is_number() ||
        !m.value("cols", json()).is_number()) {
      return fail(Errc::invalid_argument, fmt::format("{} is not an opencv-matrix (rows, cols, dt, data)", key));
    }
    const double rows = m["rows"].get<double>(), cols = m["cols"].get<double>();
    if (!(rows >= 0 && rows <= 16 && cols >= 0 && cols <= 16 && rows == std::floor(rows) && cols == std::floor(cols)))
      return fail(Errc::invalid_argument, fmt::format("{} is {}x{}: expected whole numbers of rows and columns up to 16", key, rows, cols));
    MatrixField f{static_cast<int>(rows), static_cast<int>(cols), {}};
    for (const json& v : m["data"]) {
      if (!v.is_number()) return fail(Errc::invalid_argument, fmt::format("{} holds a non-number", key));
      f.data.push_back(v.get<double>());
    }
    matrices[key] = std::move(f);
  }
  return assemble(number("image_width"), number("image_height"), matrices, number("avg_reprojection_error"));
}

}  // namespace

Result<CameraIntrinsics> parse_camera_intrinsics_yaml(std::string_view text) {
  // OpenCV's YAML is a small, regular subset: top-level "key: value" scalars and
  // "key: !!opencv-matrix" maps with rows, cols, dt and a flow sequence "data: [ ... ]" that may
  // span lines.
  if (!detail::trim(text).starts_with("%YAML")) return fail(Errc::io, "not an OpenCV YAML file: no '%YAML' line");
  std::map<std::string, double> scalars;
  std::map<std::string, MatrixField> matrices;
  std::string current_matrix;
  std::string data_buffer;
  bool in_data = false;
  std::size_t line_number = 0;
  for (const std::string_view raw : detail::split_lines(text)) {
    ++line_number;
    const std::string_view line = detail::trim(raw.substr(0, raw.find('#')));
    if (line.empty() || line.front() == '%' || line == "---") continue;
    if (in_data) {
      data_buffer += ' ';
      data_buffer += line;
      if (line.find(']') == std::string_view::npos) continue;
    } else {
      const auto colon = line.find(':');
      if (colon == std::string_view::npos) {
        return fail(Errc::invalid_argument, fmt::format("line {}: expected 'key: value'", line_number));
      }
      const std::string key(detail::trim(line.substr(0, colon)));
      const std::string_view value = detail::trim(line.substr(colon + 1));
      const bool indented = !raw.empty() && (raw.front() == ' ' || raw.front() == '\t');
      if (!indented) {
        current_matrix.clear();
        if (value.starts_with("!!opencv-matrix")) {
          current_matrix = key;
          matrices[key] = {};
        } else if (!value.empty()) {
          if (const auto v = detail::parse_double(value)) scalars[key] = *v;
        }
        continue;
      }
      if (current_matrix.empty()) continue;
      MatrixField& m = matrices[current_matrix];
      if (key == "rows" || key == "cols") {
        const auto v = detail::parse_int(value);
        if (!v || *v <= 0 || *v > 16)
          return fail(Errc::invalid_argument, fmt::format("line {}: {} '{}' must be a whole number from 1 to 16", line_number, key, value));
        (key == "rows" ? m.rows : m.cols) = static_cast<int>(*v);
        continue;
      }
      if (key != "data") continue;
      data_buffer = std::string(value);
      if (value.find(']') == std::string_view::npos) {
        in_data = true;
        continue;
      }
    }
    in_data = false;
    const auto open = data_buffer.find('[');
    const auto close = data_buffer.find(']');
    if (open == std::string::npos || close == std::string::npos || close < open) {
      return fail(Errc::invalid_argument, fmt::format("line {}: data of {} is not '[ ... ]'", line_number, current_matrix));
    }
    auto numbers = detail::parse_numbers(std::string_view(data_buffer).substr(open + 1, close - open - 1), line_number);
    if (!numbers) return fail(numbers.error(), current_matrix + ": ");
    matrices[current_matrix].data = std::move(*numbers);
  }
  if (in_data) return fail(Errc::io, fmt::format("data of {} is not closed with ']' (truncated?)", current_matrix));
  const auto get = [&](const char* key) -> std::optional<double> {
    const auto it = scalars.find(key);
    return it == scalars.end() ? std::nullopt : std::optional<double>(it->second);
  };
  return assemble(get("image_width"), get("image_height"), matrices, get("avg_reprojection_error"));
}

Result<CameraIntrinsics> read_camera_intrinsics(const std::filesystem::path& path) {
  auto text = detail::read_file(path);
  if (!text) return std::unexpected(text.error());
  const std::string s = detail::suffix(path);
  Result<CameraIntrinsics> c = [&]() -> Result<CameraIntrinsics> {
    if (s == ".json") {
      try {
        return parse_json(*text);
      } catch (const json::exception& e) {
        return fail(Errc::invalid_argument, fmt::format("unexpected content: {}", e.what()));
      }
    }
    if (s == ".yml" || s == ".yaml") return parse_camera_intrinsics_yaml(*text);
    return fail(Errc::invalid_argument, fmt::format("unknown intrinsics extension '{}'; expected .yml, .yaml or .json", s));
  }();
  if (!c) return fail(c.error(), path.string() + ": ");
  return c;
}

Result<void> write_camera_intrinsics(const std::filesystem::path& path, const CameraIntrinsics& camera) {
  if (auto ok = validate(camera); !ok) return ok;
  const std::string s = detail::suffix(path);
  // OpenCV cannot read a 1x0 matrix; no distortion is written as five zeros.
  CameraIntrinsics c = camera;
  if (c.distortion.empty()) c.distortion.assign(5, 0.0);
  std::vector<double> k(9);
  for (int i = 0; i < 9; ++i) k[static_cast<std::size_t>(i)] = c.K(i / 3, i % 3);
  if (s == ".json") {
    json doc{{"image_width", c.image_width},
             {"image_height", c.image_height},
             {"camera_matrix", {{"type_id", "opencv-matrix"}, {"rows", 3}, {"cols", 3}, {"dt", "d"}, {"data", k}}},
             {"distortion_coefficients",
              {{"type_id", "opencv-matrix"}, {"rows", 1}, {"cols", c.distortion.size()}, {"dt", "d"}, {"data", c.distortion}}}};
    if (c.rms_px) doc["avg_reprojection_error"] = *c.rms_px;
    return detail::write_file(path, doc.dump(4) + "\n");
  }
  if (s != ".yml" && s != ".yaml") {
    return fail(Errc::invalid_argument, fmt::format("{}: write intrinsics as .yml, .yaml or .json", path.string()));
  }
  const auto join = [](const std::vector<double>& v) {
    std::string out;
    for (std::size_t i = 0; i < v.size(); ++i) out += (i ? ", " : " ") + detail::format_double(v[i]);
    return out + " ";
  };
  std::string out = fmt::format("%YAML:1.0\n---\nimage_width: {}\nimage_height: {}\n", c.image_width, c.image_height);
  out += fmt::format("camera_matrix: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [{}]\n", join(k));
  out += fmt::format("distortion_coefficients: !!opencv-matrix\n   rows: 1\n   cols: {}\n   dt: d\n   data: [{}]\n",
                     c.distortion.size(), join(c.distortion));
  if (c.rms_px) out += fmt::format("avg_reprojection_error: {}\n", detail::format_double(*c.rms_px));
  return detail::write_file(path, out);
}

}  // namespace ignav::io
