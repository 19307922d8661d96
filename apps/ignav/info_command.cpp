// SPDX-License-Identifier: BSD-3-Clause
// ignav info PATH: what a file holds (volume, mesh, points, transforms, recording, camera, tools).
// The file's description is tasks/info.hpp's; this prints it.
#include <fmt/format.h>
#include <fmt/ranges.h>

#include "cli.hpp"
#include "ignav/tasks/info.hpp"

namespace ignav::cli {
namespace {

using nlohmann::json;

void print_human(const std::filesystem::path& path, const json& info) {
  const std::string kind = info["kind"];
  fmt::print("{}: {}\n", path.string(), kind);
  const auto triple = [](const json& a) {
    return fmt::format("({:.6g}, {:.6g}, {:.6g})", a[0].get<double>(), a[1].get<double>(), a[2].get<double>());
  };
  if (kind == "volume") {
    fmt::print("  dimensions   {} x {} x {} voxels ({})\n", info["dimensions"][0].get<int>(), info["dimensions"][1].get<int>(),
               info["dimensions"][2].get<int>(), info["scalar_type"].get<std::string>());
    fmt::print("  spacing      {} mm\n", triple(info["spacing_mm"]));
    fmt::print("  origin       {} mm LPS\n", triple(info["origin_lps_mm"]));
    const auto& d = info["direction"];
    fmt::print("  direction    [{:.6g} {:.6g} {:.6g}; {:.6g} {:.6g} {:.6g}; {:.6g} {:.6g} {:.6g}]\n", d[0].get<double>(),
               d[1].get<double>(), d[2].get<double>(), d[3].get<double>(), d[4].get<double>(), d[5].get<double>(),
               d[6].get<double>(), d[7].get<double>(), d[8].get<double>());
    fmt::print("  value range  {} .. {}\n", info["value_range"][0].get<double>(), info["value_range"][1].get<double>());
  } else if (kind == "mesh") {
    fmt::print("  points {}, cells {} ({} triangles, {} lines)\n", info["points"].get<std::size_t>(),
               info["cells"].get<std::size_t>(), info["triangles"].get<std::size_t>(), info["lines"].get<std::size_t>());
    fmt::print("  bounds {} .. {} mm\n", triple(info["bounds_mm"]["min"]), triple(info["bounds_mm"]["max"]));
    fmt::print("  area   {:.2f} mm^2\n", info["area_mm2"].get<double>());
  } else if (kind == "points") {
    fmt::print("  {} points, centroid {} mm LPS\n", info["count"].get<std::size_t>(), triple(info["centroid_lps_mm"]));
    for (const auto& m : info["markups"]) {
      fmt::print("  {} '{}':\n", m["type"].get<std::string>(), m["name"].get<std::string>());
      for (const auto& p : m["points"]) {
        if (p["defined"].get<bool>()) {
          fmt::print("    {:<10} {}\n", p["label"].get<std::string>(), triple(p["p_lps_mm"]));
        } else {
          fmt::print("    {:<10} (not placed)\n", p["label"].get<std::string>());
        }
      }
    }
  } else if (kind == "transforms") {
    fmt::print("  {} matrices\n", info["count"].get<std::size_t>());
    std::size_t i = 0;
    for (const auto& t : info["transforms"]) {
      const auto& T = t["T"];
      fmt::print("  [{}]{}\n", i++, t["rigid"].get<bool>() ? fmt::format(" rigid, {:.3f} deg, {:.3f} mm", t["rotation_deg"].get<double>(),
                                                                       t["translation_mm"].get<double>())
                                                            : std::string(" not rigid"));
      for (int r = 0; r < 4; ++r) {
        fmt::print("    {:12.6f} {:12.6f} {:12.6f} {:12.6f}\n", T[4 * r].get<double>(), T[4 * r + 1].get<double>(),
                   T[4 * r + 2].get<double>(), T[4 * r + 3].get<double>());
      }
      if (i == 5 && info["count"].get<std::size_t>() > 6) {
        fmt::print("  ... ({} more)\n", info["count"].get<std::size_t>() - 5);
        break;
      }
    }
  } else if (kind == "recording") {
    fmt::print("  frames {}, duration {:.3f} s, rate {:.1f} Hz{}\n", info["frames"].get<std::size_t>(),
               info["duration_s"].get<double>(), info["rate_hz"].get<double>(),
               info["complete"].get<bool>() ? "" : " (cut short: the recording was not closed)");
    for (const auto& t : info["transforms"]) {
      fmt::print("  {:<28} OK in {} frames\n", t["name"].get<std::string>(), t["frames_ok"].get<std::size_t>());
    }
    if (info["image_size"][0].get<std::size_t>() > 0) {
      fmt::print("  images {} x {}\n", info["image_size"][0].get<std::size_t>(), info["image_size"][1].get<std::size_t>());
    }
  } else if (kind == "camera") {
    fmt::print("  {} x {} px, fx {:.3f} fy {:.3f} cx {:.3f} cy {:.3f} (horizontal FOV {:.1f} deg)\n",
               info["image_size"][0].get<int>(), info["image_size"][1].get<int>(), info["fx"].get<double>(),
               info["fy"].get<double>(), info["cx"].get<double>(), info["cy"].get<double>(),
               info["horizontal_fov_deg"].get<double>());
    fmt::print("  distortion {}\n", fmt::join(info["distortion"].get<std::vector<double>>(), " "));
  } else if (kind == "tools") {
    for (const auto& t : info["tools"]) {
      fmt::print("  {} ({}): markers {}\n", t["name"].get<std::string>(), t["dictionary"].get<std::string>(),
                 fmt::join(t["marker_ids"].get<std::vector<int>>(), ", "));
    }
  }
}

}  // namespace

void add_info_command(CLI::App& app, int& exit_code) {
  auto* cmd = app.add_subcommand("info", "describe a volume, mesh, point set, transform, recording, camera or tool file");
  auto path = std::make_shared<std::filesystem::path>();
  auto common = std::make_shared<Common>();
  cmd->add_option("path", *path, "file or folder (a DICOM series or a folder of 4x4 matrices)")->required();
  add_common(*cmd, *common);
  cmd->footer("Examples:\n  ignav info ct/                 # a DICOM folder\n  ignav info --json ct.nrrd\n"
              "  ignav info session.igs.mha     # a PLUS recording");
  cmd->callback([path, common, &exit_code] {
    auto info = tasks::describe_file(*path);
    if (!info) {
      exit_code = report("info", info.error());
      return;
    }
    (*info)["path"] = path->string();
    if (common->json) {
      print_json(*info);
    } else {
      print_human(*path, *info);
    }
  });
}

}  // namespace ignav::cli
