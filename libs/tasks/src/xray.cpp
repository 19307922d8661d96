// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/tasks/xray.hpp"

#include <algorithm>
#include <chrono>
#include <fstream>
#include <numeric>
#include <numbers>
#include <random>

#include <Eigen/Eigenvalues>
#include <fmt/format.h>
#include <opencv2/imgcodecs.hpp>

#include "ignav/core/rigid.hpp"
#include "ignav/io/carm_io.hpp"
#include "ignav/io/json_values.hpp"
#include "ignav/io/mesh_io.hpp"
#include "ignav/io/plan_io.hpp"
#include "ignav/io/transform_io.hpp"
#include "ignav/io/volume_io.hpp"
#include "ignav/xray/metrics.hpp"

namespace ignav::tasks {

using nlohmann::json;

namespace {

Result<Rigid3> read_pose(const std::filesystem::path& file, std::string_view name) {
  auto matrices = io::read_matrices(file);
  if (!matrices) return std::unexpected(matrices.error());
  if (matrices->size() != 1) return fail(Errc::invalid_argument, fmt::format("{}: expected one 4x4 {}, found {}", file.string(), name, matrices->size()));
  auto T = to_rigid(matrices->front());
  if (!T) return fail(T.error(), fmt::format("{}: {} ", file.string(), name));
  return *T;
}

Result<void> write_bytes(const std::filesystem::path& file, const std::string& bytes) {
  std::ofstream out(file, std::ios::binary);
  if (!out.write(bytes.data(), static_cast<std::streamsize>(bytes.size())) || !out.flush()) return fail(Errc::io, fmt::format("{}: could not write it", file.string()));
  return {};
}

}  // namespace

Result<json> render_drrs(const DrrTaskOptions& o) {
  const auto start = std::chrono::steady_clock::now();
  auto views = io::read_carm_geometry(o.geometry);
  if (!views) return std::unexpected(views.error());
  auto T = read_pose(o.pose, "T_carm_ct");
  if (!T) return std::unexpected(T.error());
  auto ct = io::read_volume(o.ct);
  if (!ct) return std::unexpected(ct.error());
  auto mu = xray::attenuation(*ct, o.mu_water_per_mm);
  if (!mu) return std::unexpected(mu.error());
  for (const auto& v : *views)
    if (!xray::view_sees_volume(*mu, v, *T))
      return fail(Errc::invalid_argument, fmt::format("view '{}' misses the CT where {} puts it: no ray meets the volume", v.name, o.pose.string()));
  std::error_code ec;
  std::filesystem::create_directories(o.out, ec);
  if (ec) return fail(Errc::io, fmt::format("{}: cannot create the folder: {}", o.out.string(), ec.message()));
  json rows = json::array();
  std::vector<CarmView> written = *views;
  for (std::size_t i = 0; i < views->size(); ++i) {
    const auto& v = (*views)[i];
    const auto t0 = std::chrono::steady_clock::now();
    auto drr = xray::render_drr(*mu, v, *T, o.drr);
    if (!drr) return std::unexpected(drr.error());
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const auto file = o.out / (v.name + ".nrrd");
    if (auto ok = io::write_radiograph(file, *drr, v.pixel_mm); !ok) return std::unexpected(ok.error());
    written[i].image = file.filename().string();
    const double sum = std::accumulate(drr->values.begin(), drr->values.end(), 0.0);
    rows.push_back({{"name", v.name},
                    {"file", file.string()},
                    {"columns", drr->columns},
                    {"rows", drr->rows},
                    {"max", *std::max_element(drr->values.begin(), drr->values.end())},
                    {"mean", sum / static_cast<double>(drr->values.size())},
                    {"seconds", seconds}});
    if (o.progress) o.progress(static_cast<double>(i + 1) / static_cast<double>(views->size()));
  }
  const auto geometry = o.out / "geometry.json";
  if (auto ok = io::write_carm_geometry(geometry, written); !ok) return std::unexpected(ok.error());
  return json{{"views", rows},
              {"geometry", geometry.string()},
              {"seconds", std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count()}};
}

Result<Eigen::Vector3d> views_isocentre(const std::vector<CarmView>& views) {
  if (views.size() < 2) return fail(Errc::invalid_argument, "the isocentre needs at least 2 views: give --init");
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  for (const auto& v : views) {
    const Eigen::Vector3d centre = pixel_centre(v, 0.5 * (v.size_px[0] - 1), 0.5 * (v.size_px[1] - 1));
    const Eigen::Vector3d d = (centre - v.source_mm).normalized();
    const Eigen::Matrix3d P = Eigen::Matrix3d::Identity() - d * d.transpose();  // distance to the ray, squared: |P (x - s)|^2
    A += P;
    b += P * v.source_mm;
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(A);  // ascending
  if (!(eig.eigenvalues()(0) > 1e-6 * eig.eigenvalues()(2)))
    return fail(Errc::invalid_argument, "the views' central rays are parallel: no isocentre; give --init");
  return Eigen::Vector3d(A.ldlt().solve(b));
}

Result<std::string> overlay_png(const Radiograph& image, const Radiograph& model) {
  if (image.values.empty() || image.columns != model.columns || image.rows != model.rows)
    return fail(Errc::invalid_argument, fmt::format("an overlay needs a radiograph and a model of one size ({}x{} and {}x{})", image.columns, image.rows,
                                                    model.columns, model.rows));
  std::vector<float> sorted = image.values;
  std::sort(sorted.begin(), sorted.end());
  const float lo = sorted[sorted.size() / 100], hi = std::max(lo + 1e-6f, sorted[sorted.size() * 99 / 100]);
  const auto g = xray::sobel(model);
  std::vector<float> magnitude(model.values.size());
  for (std::size_t i = 0; i < magnitude.size(); ++i) magnitude[i] = std::hypot(g.dx.values[i], g.dy.values[i]);
  std::vector<float> m_sorted = magnitude;
  std::nth_element(m_sorted.begin(), m_sorted.begin() + static_cast<std::ptrdiff_t>(m_sorted.size() * 95 / 100), m_sorted.end());
  const float edge = m_sorted[m_sorted.size() * 95 / 100];  // the strongest 5 % of the model's gradients
  cv::Mat out(image.rows, image.columns, CV_8UC3);
  for (int r = 0; r < image.rows; ++r)
    for (int c = 0; c < image.columns; ++c) {
      const std::size_t i = static_cast<std::size_t>(r) * static_cast<std::size_t>(image.columns) + static_cast<std::size_t>(c);
      const auto grey = static_cast<unsigned char>(std::clamp(255.0f * (1.0f - (image.values[i] - lo) / (hi - lo)), 0.0f, 255.0f));
      out.at<cv::Vec3b>(r, c) = edge > 0 && magnitude[i] > edge ? cv::Vec3b(0, 230, 0) : cv::Vec3b(grey, grey, grey);
    }
  std::vector<unsigned char> png;
  if (!cv::imencode(".png", out, png)) return fail(Errc::io, "the overlay could not be encoded as PNG");
  return std::string(png.begin(), png.end());
}

namespace {

/// The component's projection at T_carm_component added onto a view's model (nothing where it
/// does not project: it reaches the source's plane).
void add_component(const xray::Component& component, const CarmView& view, const Rigid3& T_carm_component, Radiograph& model) {
  if (auto p = xray::render_component(component, view, T_carm_component))
    for (std::size_t k = 0; k < p->values.size(); ++k) model.values[k] += p->values[k];
}

}  // namespace

Result<Radiograph> overlay_model(const XrayInputs& in, std::size_t view, const Rigid3& T_carm_ct, const std::optional<Rigid3>& T_carm_component) {
  if (view >= in.views.size())
    return fail(Errc::invalid_argument, fmt::format("there is no view {}: the geometry has {} (0 to {})", view, in.views.size(), in.views.size() - 1));
  auto drr = xray::render_drr(in.mu, in.views[view].view, T_carm_ct);
  if (!drr) return std::unexpected(drr.error());
  if (in.component && T_carm_component) add_component(*in.component, in.views[view].view, *T_carm_component, *drr);
  return drr;
}

Result<XrayInputs> load_xray_inputs(const XrayRegistrationTaskOptions& o) {
  XrayInputs in;
  auto views = io::read_carm_geometry(o.geometry);
  if (!views) return std::unexpected(views.error());
  for (const auto& v : *views) {
    if (v.image.empty()) return fail(Errc::invalid_argument, fmt::format("{}: view '{}' names no image", o.geometry.string(), v.name));
    auto image = io::read_radiograph(io::view_image_path(o.geometry, v));
    if (!image) return std::unexpected(image.error());
    in.views.push_back({v, std::move(*image)});
  }
  auto ct = io::read_volume(o.ct);
  if (!ct) return std::unexpected(ct.error());
  in.ct = std::move(*ct);
  auto mu = xray::attenuation(in.ct, o.mu_water_per_mm);
  if (!mu) return std::unexpected(mu.error());
  in.mu = std::move(*mu);
  if (!o.init.empty()) {
    auto T = read_pose(o.init, "T_carm_ct");
    if (!T) return std::unexpected(T.error());
    in.T_start = *T;
  } else {
    auto iso = views_isocentre(*views);
    if (!iso) return std::unexpected(iso.error());
    in.T_start.translation() = *iso - in.ct.centre_lps_mm();
    in.isocentre_mm = *iso;
  }
  if (!o.component.empty()) {
    auto mesh = io::read_mesh(o.component);
    if (!mesh) return std::unexpected(mesh.error());
    auto component = xray::make_component(std::move(*mesh), o.component_mu_per_mm);
    if (!component) return fail(component.error(), fmt::format("{}: ", o.component.string()));
    in.component = std::move(*component);
  }
  if (!o.component_init.empty()) {
    if (!in.component) return fail(Errc::invalid_argument, "a start for the component (--component-init) needs the component (--component)");
    auto T = read_pose(o.component_init, "T_carm_component");
    if (!T) return std::unexpected(T.error());
    in.T_component_start = *T;
  }
  return in;
}

namespace {

struct ComponentFound {
  xray::ComponentRegistrationResult result;
  Rigid3 start;
  bool located = false;
};

/// The component registered on the patient's DRRs (the backgrounds), from its given start or located.
Result<ComponentFound> register_component_task(const XrayInputs& in, const XrayRegistrationTaskOptions& o, std::span<const Radiograph> backgrounds) {
  ComponentFound out;
  xray::ComponentRegistrationOptions options = o.component_registration;
  if (in.T_component_start) {
    out.start = *in.T_component_start;
  } else {
    auto located = xray::locate_component(*in.component, in.views, backgrounds);
    if (!located) return fail(located.error(), "the component, without --component-init: ");
    out.start = *located;
    out.located = true;
    // A located start is tens of mm and degrees off (its moments): search wider.
    options.search_mm *= 1.5;
    options.search_deg *= 2;
    options.global_restarts = std::max(options.global_restarts, 3);
  }
  auto r = xray::register_component(*in.component, in.views, backgrounds, out.start, options);
  if (!r) return std::unexpected(r.error());
  out.result = std::move(*r);
  return out;
}

}  // namespace

Result<json> register_xray(const XrayRegistrationTaskOptions& o) {
  auto in = load_xray_inputs(o);
  if (!in) return std::unexpected(in.error());
  return register_xray(*in, o);
}

Result<json> register_xray(const XrayInputs& in, const XrayRegistrationTaskOptions& o) {
  const auto start = std::chrono::steady_clock::now();
  const auto& xviews = in.views;
  json report;
  if (in.isocentre_mm) report["isocentre_mm"] = io::json_xyz(*in.isocentre_mm);
  auto r = xray::register_3d2d(in.mu, xviews, in.T_start, o.registration);
  if (!r) return std::unexpected(r.error());
  std::error_code ec;
  std::filesystem::create_directories(o.out, ec);
  if (ec) return fail(Errc::io, fmt::format("{}: cannot create the folder: {}", o.out.string(), ec.message()));
  if (auto ok = io::write_matrices(o.out / "T_carm_ct.txt", {r->T_carm_ct.matrix()}); !ok) return std::unexpected(ok.error());
  std::vector<Radiograph> drrs;  // the patient's, the component's backgrounds
  for (std::size_t i = 0; i < xviews.size(); ++i) {
    auto drr = overlay_model(in, i, r->T_carm_ct);
    if (!drr) return std::unexpected(drr.error());
    drrs.push_back(std::move(*drr));
  }
  const auto named = [&](const std::vector<double>& values) {
    json rows = json::array();
    for (std::size_t i = 0; i < xviews.size() && i < values.size(); ++i) rows.push_back({{"name", xviews[i].view.name}, {"value", values[i]}});
    return rows;
  };
  std::optional<Rigid3> T_carm_component;
  if (in.component) {
    auto c = register_component_task(in, o, drrs);
    if (!c) return std::unexpected(c.error());
    T_carm_component = c->result.T_carm_component;
    const Rigid3 T_ct_component = r->T_carm_ct.inverse() * c->result.T_carm_component;
    if (auto ok = io::write_matrices(o.out / "T_carm_component.txt", {c->result.T_carm_component.matrix()}); !ok) return std::unexpected(ok.error());
    if (auto ok = io::write_matrices(o.out / "T_ct_component.txt", {T_ct_component.matrix()}); !ok) return std::unexpected(ok.error());
    report["T_carm_component"] = io::to_json_row_major(c->result.T_carm_component.matrix());
    report["T_ct_component"] = io::to_json_row_major(T_ct_component.matrix());
    report["component"] = {{"start", c->located ? "located" : "given"},
                           {"T_start", io::to_json_row_major(c->start.matrix())},
                           {"metric", std::string(xray::to_string(o.component_registration.metric))},
                           {"similarity", {{"views", named(c->result.similarity_per_view)}, {"mean", c->result.similarity}}},
                           {"evaluations", c->result.evaluations},
                           {"seconds", c->result.seconds}};
  }
  // What the overlays outline: the patient, and the component where there is one.
  if (T_carm_component)
    for (std::size_t i = 0; i < xviews.size(); ++i) add_component(*in.component, xviews[i].view, *T_carm_component, drrs[i]);
  json overlays = json::array();
  for (std::size_t i = 0; i < xviews.size(); ++i) {
    const auto file = o.out / (xviews[i].view.name + "_overlay.png");
    auto png = overlay_png(xviews[i].image, drrs[i]);
    if (!png) return std::unexpected(png.error());
    if (auto ok = write_bytes(file, *png); !ok) return std::unexpected(ok.error());
    overlays.push_back(file.string());
  }
  report.update(json{{"T_carm_ct", io::to_json_row_major(r->T_carm_ct.matrix())},
                     {"T_start", io::to_json_row_major(in.T_start.matrix())},
                     {"metric", std::string(xray::to_string(o.registration.metric))},
                     {"similarity", {{"views", named(r->similarity_per_view)}, {"mean", r->similarity}}},
                     {"evaluations", r->evaluations},
                     {"overlays", overlays},
                     {"transform", (o.out / "T_carm_ct.txt").string()},
                     {"seconds", std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count()}});
  return report;
}

Result<std::pair<int, int>> parse_vertebra_range(std::string_view text) {
  const auto index = [](std::string_view name) -> std::optional<int> {
    for (int k = 0; k < sim::vertebra_count; ++k)
      if (sim::vertebra_name(k) == name) return k;
    return std::nullopt;
  };
  const auto dash = text.find('-');
  const auto first = index(text.substr(0, dash)), last = index(dash == std::string_view::npos ? text : text.substr(dash + 1));
  if (!first || !last || *first > *last)
    return fail(Errc::invalid_argument, fmt::format("'{}' is not a range of vertebrae from T1 to L5 such as L2-L4 (superior first)", text));
  return std::pair{*first, *last};
}

Result<json> simulate_spine_xray(const SpineXrayTaskOptions& o) {
  const auto start = std::chrono::steady_clock::now();
  if (o.view_angles_deg.empty()) return fail(Errc::invalid_argument, "no views: give at least one angle");
  for (const double x : {o.offset_mm, o.offset_deg, o.start_mm, o.start_deg})
    if (!(x >= 0) || !std::isfinite(x)) return fail(Errc::invalid_argument, fmt::format("the poses' offsets must be 0 or more, not {}", x));
  auto phantom = sim::spine_phantom(o.phantom);
  if (!phantom) return std::unexpected(phantom.error());
  // The guide's trajectory: named, or the middle vertebra's.
  std::optional<Trajectory> on;
  if (o.guide_on != "none") {
    const auto& all = phantom->plan.trajectories;
    if (o.guide_on.empty()) {
      on = all[all.size() / 2];
    } else {
      const auto it = std::find_if(all.begin(), all.end(), [&](const Trajectory& t) { return t.label == o.guide_on; });
      if (it == all.end()) {
        std::string names;
        for (const auto& t : all) names += (names.empty() ? "" : ", ") + t.label;
        return fail(Errc::invalid_argument, fmt::format("the phantom has no trajectory '{}'; it has: {}", o.guide_on, names));
      }
      on = *it;
    }
  }
  // The CT's centre at the isocentre, then the offset.
  std::mt19937 rng(o.pose_seed);
  std::normal_distribution<double> n(0, 1);
  const auto direction = [&] {
    Eigen::Vector3d d(n(rng), n(rng), n(rng));
    return Eigen::Vector3d(d.normalized());
  };
  Rigid3 T_carm_ct = Rigid3::Identity();
  T_carm_ct.linear() = so3_exp(direction() * o.offset_deg * std::numbers::pi / 180);
  T_carm_ct.translation() = direction() * o.offset_mm - T_carm_ct.linear() * phantom->ct.centre_lps_mm();
  auto mu = xray::attenuation(phantom->ct);
  if (!mu) return std::unexpected(mu.error());
  std::optional<xray::Component> guide;
  Rigid3 T_carm_component = Rigid3::Identity();
  if (on) {
    auto c = xray::make_component(sim::drill_guide_mesh());
    if (!c) return std::unexpected(c.error());
    guide = std::move(*c);
    T_carm_component = T_carm_ct * sim::drill_guide_on(*on, o.stand_off_mm, o.roll_deg * std::numbers::pi / 180);
  }
  std::vector<CarmView> views;
  for (const double angle : o.view_angles_deg) {
    const std::string name = angle == 0 ? "AP" : angle == 90 ? "LAT" : fmt::format("OBL{:g}", angle);
    views.push_back(standard_view(name, angle, o.geometry));
    views.back().image = name + ".nrrd";
  }
  std::vector<sim::PlacedComponent> placed;
  if (guide) placed.push_back({&*guide, T_carm_component});
  auto shots = sim::simulate_radiographs(&*mu, T_carm_ct, placed, views, o.exposure);
  if (!shots) return std::unexpected(shots.error());

  std::error_code ec;
  std::filesystem::create_directories(o.out, ec);
  if (ec) return fail(Errc::io, fmt::format("{}: cannot create the folder: {}", o.out.string(), ec.message()));
  if (auto ok = io::write_volume(o.out / "ct.nrrd", phantom->ct); !ok) return std::unexpected(ok.error());
  if (auto ok = io::write_plan(o.out / "plan.mrk.json", phantom->plan); !ok) return std::unexpected(ok.error());
  json view_rows = json::array();
  for (std::size_t i = 0; i < views.size(); ++i) {
    if (auto ok = io::write_radiograph(o.out / views[i].image, (*shots)[i].radiograph, views[i].pixel_mm); !ok) return std::unexpected(ok.error());
    view_rows.push_back({{"name", views[i].name}, {"file", (o.out / views[i].image).string()}});
  }
  if (auto ok = io::write_carm_geometry(o.out / "geometry.json", views); !ok) return std::unexpected(ok.error());
  json truth{{"generator", "ignav sim spine-xray"}, {"T_carm_ct", io::to_json_row_major(T_carm_ct.matrix())}};
  std::string mesh_file, start_file;
  if (guide) {
    mesh_file = (o.out / "drill_guide.stl").string();
    if (auto ok = io::write_mesh(mesh_file, guide->mesh); !ok) return std::unexpected(ok.error());
    Rigid3 off = Rigid3::Identity();
    off.linear() = so3_exp(direction() * o.start_deg * std::numbers::pi / 180);
    off.translation() = direction() * o.start_mm;
    start_file = (o.out / "T_carm_component_start.txt").string();
    if (auto ok = io::write_matrices(start_file, {(T_carm_component * off).matrix()}); !ok) return std::unexpected(ok.error());
    truth["T_carm_component"] = io::to_json_row_major(T_carm_component.matrix());
    truth["T_ct_component"] = io::to_json_row_major((T_carm_ct.inverse() * T_carm_component).matrix());
    truth["guide_trajectory"] = on->label;
  }
  if (auto ok = io::write_json_file(o.out / "truth.json", truth); !ok) return std::unexpected(ok.error());
  json report{{"ct", (o.out / "ct.nrrd").string()},
              {"plan", (o.out / "plan.mrk.json").string()},
              {"mesh", mesh_file},
              {"component_start", start_file},
              {"geometry", (o.out / "geometry.json").string()},
              {"views", view_rows},
              {"truth", (o.out / "truth.json").string()},
              {"guide_trajectory", on ? on->label : ""},
              {"T_carm_ct", truth["T_carm_ct"]},
              {"seconds", std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count()}};
  if (guide) report["T_carm_component"] = truth["T_carm_component"];
  return report;
}

}  // namespace ignav::tasks
