// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/io/carm_io.hpp"

#include <cmath>
#include <set>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "ignav/io/json_values.hpp"
#include "ignav/io/volume_io.hpp"
#include "json_util.hpp"
#include "text_util.hpp"

namespace ignav::io {

using nlohmann::json;

namespace {

template <int N>
Result<Eigen::Matrix<double, N, 1>> numbers(const json& doc, const char* key) {
  if (!doc.contains(key) || !doc[key].is_array() || doc[key].size() != N)
    return fail(Errc::invalid_argument, fmt::format("\"{}\" must be {} numbers", key, N));
  Eigen::Matrix<double, N, 1> out;
  for (int i = 0; i < N; ++i) {
    const auto& v = doc[key][static_cast<std::size_t>(i)];
    if (!v.is_number() || !std::isfinite(v.get<double>())) return fail(Errc::invalid_argument, fmt::format("\"{}\" must hold {} finite numbers", key, N));
    out(i) = v.get<double>();
  }
  return out;
}

Result<CarmView> view_from(const json& v) {
  if (!v.is_object()) return fail(Errc::invalid_argument, "a view must be a JSON object");
  CarmView out;
  if (!v.contains("name") || !v["name"].is_string() || v["name"].get<std::string>().empty())
    return fail(Errc::invalid_argument, "a view needs a \"name\" (a non-empty string)");
  out.name = v["name"].get<std::string>();
  const auto in_view = [&](const Error& e) { return fail(e, fmt::format("view '{}': ", out.name)); };
  if (v.contains("image")) {
    if (!v["image"].is_string()) return in_view({Errc::invalid_argument, "\"image\" must be a file name"});
    out.image = v["image"].get<std::string>();
  }
  for (const auto& [key, into] : {std::pair{"source_mm", &out.source_mm}, std::pair{"detector_origin_mm", &out.detector_origin_mm},
                                  std::pair{"detector_u", &out.detector_u}, std::pair{"detector_v", &out.detector_v}}) {
    auto p = numbers<3>(v, key);
    if (!p) return in_view(p.error());
    *into = *p;
  }
  auto pixel = numbers<2>(v, "pixel_mm");
  if (!pixel) return in_view(pixel.error());
  out.pixel_mm = *pixel;
  auto size = numbers<2>(v, "size_px");
  if (!size) return in_view(size.error());
  for (int i = 0; i < 2; ++i) {
    if ((*size)(i) != std::floor((*size)(i)) || (*size)(i) < 1 || (*size)(i) > 65536)
      return in_view({Errc::invalid_argument, fmt::format("\"size_px\" must be two whole numbers from 1 to 65536, not {}", (*size)(i))});
    out.size_px[static_cast<std::size_t>(i)] = static_cast<int>((*size)(i));
  }
  if (auto ok = check_view(out); !ok) return std::unexpected(ok.error());
  return out;
}

}  // namespace

Result<std::vector<CarmView>> read_carm_geometry(const std::filesystem::path& path) {
  auto text = detail::read_file(path);
  if (!text) return std::unexpected(text.error());
  auto doc = detail::parse_json(*text);
  if (!doc) return fail(doc.error(), path.string() + ": ");
  if (!doc->is_object() || !doc->contains("views") || !(*doc)["views"].is_array() || (*doc)["views"].empty())
    return fail(Errc::invalid_argument, fmt::format("{}: expected {{\"views\": [...]}} with at least one view", path.string()));
  std::vector<CarmView> out;
  std::set<std::string> names;
  for (const auto& v : (*doc)["views"]) {
    auto view = view_from(v);
    if (!view) return fail(view.error(), path.string() + ": ");
    if (!names.insert(view->name).second) return fail(Errc::invalid_argument, fmt::format("{}: two views are named '{}'", path.string(), view->name));
    out.push_back(std::move(*view));
  }
  return out;
}

Result<void> write_carm_geometry(const std::filesystem::path& path, const std::vector<CarmView>& views) {
  json list = json::array();
  for (const auto& v : views) {
    if (auto ok = check_view(v); !ok) return ok;
    list.push_back({{"name", v.name},
                    {"image", v.image},
                    {"source_mm", json_xyz(v.source_mm)},
                    {"detector_origin_mm", json_xyz(v.detector_origin_mm)},
                    {"detector_u", json_xyz(v.detector_u)},
                    {"detector_v", json_xyz(v.detector_v)},
                    {"pixel_mm", {v.pixel_mm.x(), v.pixel_mm.y()}},
                    {"size_px", {v.size_px[0], v.size_px[1]}}});
  }
  return write_json_file(path, json{{"views", list}});
}

std::filesystem::path view_image_path(const std::filesystem::path& geometry, const CarmView& view) {
  return geometry.parent_path() / view.image;
}

Result<Radiograph> read_radiograph(const std::filesystem::path& path) {
  auto v = read_volume(path);
  if (!v) return std::unexpected(v.error());
  if (v->dimensions[2] != 1)
    return fail(Errc::invalid_argument, fmt::format("{}: a radiograph is a 2D image, not {}x{}x{}", path.string(), v->dimensions[0], v->dimensions[1],
                                                    v->dimensions[2]));
  Radiograph out;
  out.columns = static_cast<int>(v->dimensions[0]);
  out.rows = static_cast<int>(v->dimensions[1]);
  out.values = std::move(v->voxels);
  return out;
}

Result<void> write_radiograph(const std::filesystem::path& path, const Radiograph& image, const Eigen::Vector2d& pixel_mm) {
  if (image.columns <= 0 || image.rows <= 0 || image.values.size() != static_cast<std::size_t>(image.columns) * static_cast<std::size_t>(image.rows))
    return fail(Errc::invalid_argument, fmt::format("{}: the radiograph is {}x{} but holds {} values", path.string(), image.columns, image.rows,
                                                    image.values.size()));
  Volume v;
  v.dimensions = {static_cast<std::size_t>(image.columns), static_cast<std::size_t>(image.rows), 1};
  v.spacing_mm = Eigen::Vector3d(pixel_mm.x(), pixel_mm.y(), 1.0);
  v.voxels = image.values;
  v.stored_type = ScalarType::float32;
  VolumeWriteOptions o;
  o.two_dimensional = true;
  return write_volume(path, v, o);
}

Result<Radiograph> flat_field(const Radiograph& intensity, double I0) {
  if (!(I0 > 0) || !std::isfinite(I0)) return fail(Errc::invalid_argument, fmt::format("the flat field I0 must be positive, not {}", I0));
  Radiograph out = intensity;
  for (auto& x : out.values) {
    if (!std::isfinite(x)) return fail(Errc::invalid_argument, "the intensity image holds NaN or Inf");
    x = static_cast<float>(-std::log(std::max(static_cast<double>(x), I0 * 1e-6) / I0));
  }
  return out;
}

}  // namespace ignav::io
