// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/io/transform_io.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <set>

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "json_util.hpp"
#include "text_util.hpp"

namespace ignav::io {
namespace {

using nlohmann::json;

Result<void> check_last_row(const Eigen::Matrix4d& T, std::size_t index) {
  const double off = (T.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff();
  if (off > 1e-6) {
    return fail(Errc::invalid_argument,
                fmt::format("matrix {} has last row ({} {} {} {}), expected (0 0 0 1)", index, T(3, 0), T(3, 1),
                            T(3, 2), T(3, 3)));
  }
  return {};
}

std::string strip_comments(std::string_view text) {
  std::string out;
  for (const std::string_view line : detail::split_lines(text)) {
    out += line.substr(0, line.find('#'));
    out += '\n';
  }
  return out;
}

/// "pose2" < "pose10": digit runs compare by value.
bool natural_less(const std::string& a, const std::string& b) {
  std::size_t i = 0, j = 0;
  while (i < a.size() && j < b.size()) {
    if (std::isdigit(static_cast<unsigned char>(a[i])) && std::isdigit(static_cast<unsigned char>(b[j]))) {
      std::size_t ie = i, je = j;
      while (ie < a.size() && std::isdigit(static_cast<unsigned char>(a[ie]))) ++ie;
      while (je < b.size() && std::isdigit(static_cast<unsigned char>(b[je]))) ++je;
      const std::string_view da = std::string_view(a).substr(i, ie - i);
      const std::string_view db = std::string_view(b).substr(j, je - j);
      const auto na = da.find_first_not_of('0');
      const auto nb = db.find_first_not_of('0');
      const std::string_view sa = na == std::string_view::npos ? "" : da.substr(na);
      const std::string_view sb = nb == std::string_view::npos ? "" : db.substr(nb);
      if (sa.size() != sb.size()) return sa.size() < sb.size();
      if (sa != sb) return sa < sb;
      i = ie;
      j = je;
    } else {
      if (a[i] != b[j]) return a[i] < b[j];
      ++i;
      ++j;
    }
  }
  return a.size() - i < b.size() - j;
}

// ITK: y = A (x - c) + t + c, the linear part A and translation t from Parameters, c from
// FixedParameters. Returns the 4x4 of the file's (resampling) transform.
Result<Eigen::Matrix4d> itk_linear(std::string_view type, const std::vector<double>& p, const std::vector<double>& c) {
  Eigen::Matrix3d A = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  const auto need = [&](std::size_t n) -> Result<void> {
    if (p.size() != n) {
      return fail(Errc::invalid_argument, fmt::format("{} needs {} parameters, the file has {}", type, n, p.size()));
    }
    return {};
  };
  const std::string_view base = type.substr(0, type.find('_'));
  if (base == "AffineTransform" || base == "MatrixOffsetTransformBase" || base == "Rigid3DTransform" ||
      base == "ScalableAffineTransform") {
    if (auto ok = need(12); !ok) return std::unexpected(ok.error());
    for (int r = 0; r < 3; ++r) {
      for (int k = 0; k < 3; ++k) A(r, k) = p[static_cast<std::size_t>(3 * r + k)];
    }
    t = Eigen::Vector3d(p[9], p[10], p[11]);
  } else if (base == "Euler3DTransform") {
    if (auto ok = need(6); !ok) return std::unexpected(ok.error());
    // ITK's default order (ComputeZYX off): R = Rz * Rx * Ry.
    A = (Eigen::AngleAxisd(p[2], Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(p[0], Eigen::Vector3d::UnitX()) *
         Eigen::AngleAxisd(p[1], Eigen::Vector3d::UnitY()))
            .toRotationMatrix();
    t = Eigen::Vector3d(p[3], p[4], p[5]);
  } else if (base == "VersorRigid3DTransform" || base == "Similarity3DTransform") {
    if (auto ok = need(base == "VersorRigid3DTransform" ? 6 : 7); !ok) return std::unexpected(ok.error());
    const Eigen::Vector3d v(p[0], p[1], p[2]);
    if (v.norm() > 1.0 + 1e-9) return fail(Errc::invalid_argument, fmt::format("versor ({}, {}, {}) has norm > 1", v.x(), v.y(), v.z()));
    const double w = std::sqrt(std::max(0.0, 1.0 - v.squaredNorm()));
    A = Eigen::Quaterniond(w, v.x(), v.y(), v.z()).toRotationMatrix();
    if (base == "Similarity3DTransform") A *= p[6];
    t = Eigen::Vector3d(p[3], p[4], p[5]);
  } else if (base == "TranslationTransform") {
    if (auto ok = need(3); !ok) return std::unexpected(ok.error());
    t = Eigen::Vector3d(p[0], p[1], p[2]);
  } else {
    return fail(Errc::invalid_argument,
                fmt::format("ITK transform type '{}' is not a linear 3D transform ignav reads", type));
  }
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  if (!c.empty()) {
    if (c.size() < 3) return fail(Errc::invalid_argument, fmt::format("FixedParameters has {} values, expected 3", c.size()));
    centre = Eigen::Vector3d(c[0], c[1], c[2]);
  }
  Eigen::Matrix4d M = Eigen::Matrix4d::Identity();
  M.topLeftCorner<3, 3>() = A;
  M.topRightCorner<3, 1>() = t + centre - A * centre;
  return M;
}

Result<Eigen::Matrix4d> matrix_from_json(const json& value, std::string_view where) {
  std::vector<double> numbers;
  if (value.is_array()) {
    for (const json& item : value) {
      if (item.is_array()) {
        for (const json& x : item) numbers.push_back(x.is_number() ? x.get<double>() : std::nan(""));
      } else {
        numbers.push_back(item.is_number() ? item.get<double>() : std::nan(""));
      }
    }
  }
  if (numbers.size() != 16) {
    return fail(Errc::invalid_argument, fmt::format("{}: expected 16 numbers (4x4 row-major), got {}", where, numbers.size()));
  }
  Eigen::Matrix4d T;
  for (int i = 0; i < 16; ++i) {
    if (!std::isfinite(numbers[static_cast<std::size_t>(i)])) {
      return fail(Errc::invalid_argument, fmt::format("{}: entry {} is not a finite number", where, i));
    }
    T(i / 4, i % 4) = numbers[static_cast<std::size_t>(i)];
  }
  if (auto ok = check_last_row(T, 0); !ok) return fail(ok.error(), std::string(where) + ": ");
  return T;
}

bool looks_like_itk(std::string_view text) { return detail::trim(text).starts_with("#Insight Transform File"); }

}  // namespace

Result<std::vector<Eigen::Matrix4d>> parse_matrices(std::string_view text) {
  auto numbers = detail::parse_numbers(strip_comments(text));
  if (!numbers) return std::unexpected(numbers.error());
  if (numbers->empty()) return fail(Errc::invalid_argument, "no matrices: the file holds no numbers");
  if (numbers->size() % 16 != 0) {
    return fail(Errc::invalid_argument,
                fmt::format("{} numbers is not a whole number of 4x4 matrices (16 each): {} matrices and {} left over",
                            numbers->size(), numbers->size() / 16, numbers->size() % 16));
  }
  std::vector<Eigen::Matrix4d> out(numbers->size() / 16);
  for (std::size_t m = 0; m < out.size(); ++m) {
    for (int i = 0; i < 16; ++i) out[m](i / 4, i % 4) = (*numbers)[16 * m + static_cast<std::size_t>(i)];
    if (auto ok = check_last_row(out[m], m); !ok) return std::unexpected(ok.error());
  }
  return out;
}

Result<std::vector<Eigen::Matrix4d>> read_matrices(const std::filesystem::path& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    std::vector<std::string> names;
    for (const auto& entry : std::filesystem::directory_iterator(path)) {
      const std::string name = entry.path().filename().string();
      if (entry.is_regular_file() && !name.starts_with('.')) names.push_back(name);
    }
    if (names.empty()) return fail(Errc::not_found, fmt::format("{}: the folder holds no files", path.string()));
    std::sort(names.begin(), names.end(), natural_less);
    std::vector<Eigen::Matrix4d> all;
    for (const std::string& name : names) {
      auto one = read_matrices(path / name);
      if (!one) return std::unexpected(one.error());
      all.insert(all.end(), one->begin(), one->end());
    }
    return all;
  }
  auto text = detail::read_file(path);
  if (!text) return std::unexpected(text.error());
  const std::string s = detail::suffix(path);
  Result<std::vector<Eigen::Matrix4d>> out = [&]() -> Result<std::vector<Eigen::Matrix4d>> {
    if (s == ".tfm" || looks_like_itk(*text)) {
      auto T = parse_itk_transform(*text);
      if (!T) return std::unexpected(T.error());
      return std::vector<Eigen::Matrix4d>{*T};
    }
    if (s == ".json") {
      auto named = parse_transforms_json(*text);
      if (!named) return std::unexpected(named.error());
      std::vector<Eigen::Matrix4d> m;
      for (const auto& n : *named) m.push_back(n.T);
      return m;
    }
    return parse_matrices(*text);
  }();
  if (!out) return fail(out.error(), path.string() + ": ");
  return out;
}

Result<void> write_matrices(const std::filesystem::path& path, const std::vector<Eigen::Matrix4d>& T) {
  std::string out = fmt::format("# {} 4x4 matrices, row-major, mm\n", T.size());
  for (const auto& M : T) {
    if (!M.allFinite()) return fail(Errc::invalid_argument, "a matrix holds NaN or Inf");
    for (int r = 0; r < 4; ++r) {
      out += fmt::format("{} {} {} {}\n", detail::format_double(M(r, 0)), detail::format_double(M(r, 1)),
                         detail::format_double(M(r, 2)), detail::format_double(M(r, 3)));
    }
  }
  return detail::write_file(path, out);
}

Result<Eigen::Matrix4d> parse_itk_transform(std::string_view text) {
  if (!looks_like_itk(text)) return fail(Errc::io, "not an ITK transform file: no '#Insight Transform File' line");
  struct Entry {
    std::string type;
    std::vector<double> parameters;
    std::vector<double> fixed;
    bool has_parameters = false;
  };
  std::vector<Entry> entries;
  std::size_t line_number = 0;
  for (const std::string_view raw : detail::split_lines(text)) {
    ++line_number;
    const std::string_view line = detail::trim(raw);
    if (line.empty() || line.front() == '#') continue;
    const auto colon = line.find(':');
    if (colon == std::string_view::npos) {
      return fail(Errc::invalid_argument, fmt::format("line {}: expected 'Key: value'", line_number));
    }
    const std::string_view key = detail::trim(line.substr(0, colon));
    const std::string_view value = detail::trim(line.substr(colon + 1));
    if (key == "Transform") {
      entries.push_back(Entry{std::string(value), {}, {}, false});
    } else if (key == "Parameters" || key == "FixedParameters") {
      if (entries.empty()) return fail(Errc::invalid_argument, fmt::format("line {}: {} before Transform", line_number, key));
      auto numbers = detail::parse_numbers(value, line_number);
      if (!numbers) return std::unexpected(numbers.error());
      if (key == "Parameters") {
        entries.back().parameters = std::move(*numbers);
        entries.back().has_parameters = true;
      } else {
        entries.back().fixed = std::move(*numbers);
      }
    } else {
      return fail(Errc::invalid_argument, fmt::format("line {}: unknown key '{}'", line_number, key));
    }
  }
  if (entries.empty()) return fail(Errc::io, "ITK transform file holds no transform (truncated?)");
  // A CompositeTransform line is followed by its parts; it applies the last part first, which for
  // the file order 0..n-1 means T = T_0 * T_1 * ... * T_n-1.
  Eigen::Matrix4d file_T = Eigen::Matrix4d::Identity();
  for (const Entry& e : entries) {
    if (e.type.starts_with("CompositeTransform")) continue;
    if (!e.has_parameters) return fail(Errc::io, fmt::format("transform '{}' has no Parameters line (truncated?)", e.type));
    auto M = itk_linear(e.type, e.parameters, e.fixed);
    if (!M) return std::unexpected(M.error());
    file_T = file_T * *M;
  }
  if (std::abs(file_T.topLeftCorner<3, 3>().determinant()) < 1e-12) {
    return fail(Errc::invalid_argument, "ITK transform is singular and cannot be inverted");
  }
  return Eigen::Matrix4d(file_T.inverse());
}

Result<Eigen::Matrix4d> read_itk_transform(const std::filesystem::path& path) {
  auto text = detail::read_file(path);
  if (!text) return std::unexpected(text.error());
  auto T = parse_itk_transform(*text);
  if (!T) return fail(T.error(), path.string() + ": ");
  return T;
}

Result<void> write_itk_transform(const std::filesystem::path& path, const Eigen::Matrix4d& T_to_from) {
  if (!T_to_from.allFinite() || std::abs(T_to_from.topLeftCorner<3, 3>().determinant()) < 1e-12) {
    return fail(Errc::invalid_argument, "transform is singular or holds NaN/Inf");
  }
  if (auto ok = check_last_row(T_to_from, 0); !ok) return ok;
  const Eigen::Matrix4d F = T_to_from.inverse();  // the resampling direction ITK stores
  std::string out = "#Insight Transform File V1.0\n#Transform 0\nTransform: AffineTransform_double_3_3\nParameters:";
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) out += " " + detail::format_double(F(r, c));
  }
  for (int r = 0; r < 3; ++r) out += " " + detail::format_double(F(r, 3));
  out += "\nFixedParameters: 0 0 0\n";
  return detail::write_file(path, out);
}

Result<std::vector<NamedMatrix>> parse_transforms_json(std::string_view text) {
  auto parsed = detail::parse_json(text);
  if (!parsed) return std::unexpected(parsed.error());
  json& doc = *parsed;
  const auto one = [](const json& obj, std::string_view where) -> Result<NamedMatrix> {
    if (!obj.is_object()) return fail(Errc::invalid_argument, fmt::format("{}: expected an object", where));
    NamedMatrix out;
    bool have_matrix = false;
    for (const auto& [key, value] : obj.items()) {
      if (key == "name") {
        if (!value.is_string()) return fail(Errc::invalid_argument, fmt::format("{}.name must be a string", where));
        out.name = value.get<std::string>();
      } else if (key == "matrix" || key == "T") {
        auto T = matrix_from_json(value, fmt::format("{}.{}", where, key));
        if (!T) return std::unexpected(T.error());
        out.T = *T;
        have_matrix = true;
      } else if (key != "units" && key != "description") {
        return fail(Errc::invalid_argument,
                    fmt::format("{}: unknown key '{}' (expected name, matrix, units, description)", where, key));
      }
    }
    if (!have_matrix) return fail(Errc::invalid_argument, fmt::format("{}: no \"matrix\"", where));
    return out;
  };
  std::vector<NamedMatrix> out;
  if (doc.is_object() && doc.contains("transforms")) {
    if (!doc["transforms"].is_array()) return fail(Errc::invalid_argument, "\"transforms\" must be an array");
    for (std::size_t i = 0; i < doc["transforms"].size(); ++i) {
      auto m = one(doc["transforms"][i], fmt::format("transforms[{}]", i));
      if (!m) return std::unexpected(m.error());
      out.push_back(std::move(*m));
    }
  } else {
    if (doc.is_object() && !doc.contains("matrix") && !doc.contains("T")) {
      std::string keys;
      for (const auto& [key, value] : doc.items()) keys += fmt::format("{}'{}'", keys.empty() ? "" : ", ", key);
      return fail(Errc::invalid_argument, fmt::format("not a transforms file: expected {{\"transforms\": [...]}} or one transform with "
                                                      "\"matrix\", found {}",
                                                      keys.empty() ? std::string("an empty object") : "the keys " + keys));
    }
    auto m = one(doc, "transform");
    if (!m) return std::unexpected(m.error());
    out.push_back(std::move(*m));
  }
  return out;
}

Result<std::vector<NamedMatrix>> read_transforms_json(const std::filesystem::path& path) {
  auto text = detail::read_file(path);
  if (!text) return std::unexpected(text.error());
  auto out = parse_transforms_json(*text);
  if (!out) return fail(out.error(), path.string() + ": ");
  return out;
}

Result<void> write_transforms_json(const std::filesystem::path& path, const std::vector<NamedMatrix>& T) {
  json doc;
  doc["transforms"] = json::array();
  for (const NamedMatrix& m : T) {
    if (!m.T.allFinite()) return fail(Errc::invalid_argument, fmt::format("transform '{}' holds NaN or Inf", m.name));
    json rows = json::array();
    for (int r = 0; r < 4; ++r) rows.push_back({m.T(r, 0), m.T(r, 1), m.T(r, 2), m.T(r, 3)});
    doc["transforms"].push_back({{"name", m.name}, {"matrix", rows}, {"units", "mm"}});
  }
  return detail::write_file(path, doc.dump(2) + "\n");
}

}  // namespace ignav::io
