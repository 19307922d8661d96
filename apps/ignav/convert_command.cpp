// SPDX-License-Identifier: BSD-3-Clause
// ignav convert IN OUT: the same data in another format, chosen by OUT's extension.
#include <fmt/format.h>

#include "cli.hpp"
#include "ignav/io/camera_io.hpp"
#include "ignav/io/file_kind.hpp"
#include "ignav/io/mesh_io.hpp"
#include "ignav/io/point_set_io.hpp"
#include "ignav/io/sequence_io.hpp"
#include "ignav/io/tool_io.hpp"
#include "ignav/io/transform_io.hpp"
#include "ignav/io/volume_io.hpp"

namespace ignav::cli {
namespace {

struct ConvertOptions {
  std::filesystem::path in;
  std::filesystem::path out;
  bool ascii = false;
  bool ras = false;
  bool no_compress = false;
  Common common;
};

Result<void> convert(const ConvertOptions& o) {
  const auto in_kind = io::detect_kind(o.in);
  if (!in_kind) return std::unexpected(in_kind.error());
  const auto out_kind = io::output_kind(o.out, *in_kind);
  if (!out_kind) {
    return fail(Errc::invalid_argument, fmt::format("{}: unknown output extension '{}'", o.out.string(), o.out.extension().string()));
  }
  const io::FileKind a = *in_kind;
  const io::FileKind b = *out_kind;
  if (a == io::FileKind::volume && b == io::FileKind::volume) {
    auto v = io::read_volume(o.in);
    if (!v) return std::unexpected(v.error());
    return io::write_volume(o.out, *v, io::VolumeWriteOptions{!o.no_compress});
  }
  if ((a == io::FileKind::mesh || a == io::FileKind::points) && (b == io::FileKind::mesh || b == io::FileKind::points)) {
    std::vector<io::Markup> markups;
    Mesh mesh;
    if (a == io::FileKind::mesh) {
      auto m = io::read_mesh(o.in);
      if (!m) return std::unexpected(m.error());
      mesh = std::move(*m);
      io::Markup all;
      for (std::size_t i = 0; i < mesh.points.size(); ++i) all.points.push_back({fmt::format("P-{}", i + 1), mesh.points[i], true, ""});
      markups.push_back(std::move(all));
    } else {
      auto m = io::read_markups(o.in);
      if (!m) return std::unexpected(m.error());
      markups = std::move(*m);
      for (const auto& markup : markups) {
        for (const auto& cp : markup.points) {
          if (cp.defined) mesh.points.push_back(cp.p_lps_mm);
        }
      }
    }
    if (b == io::FileKind::mesh) return io::write_mesh(o.out, mesh, io::MeshWriteOptions{!o.ascii});
    return io::write_markups(o.out, markups, io::MarkupsWriteOptions{o.ras ? io::PatientFrame::ras : io::PatientFrame::lps});
  }
  if (a == io::FileKind::transforms && b == io::FileKind::transforms) {
    auto T = io::read_matrices(o.in);
    if (!T) return std::unexpected(T.error());
    std::string name = o.out.filename().string();
    if (name.ends_with(".tfm") || name.ends_with(".TFM")) {
      if (T->size() != 1) {
        return fail(Errc::invalid_argument, fmt::format("an ITK transform file holds one transform; {} has {}", o.in.string(), T->size()));
      }
      return io::write_itk_transform(o.out, T->front());
    }
    if (name.ends_with(".json")) {
      std::vector<io::NamedMatrix> named;
      for (const auto& M : *T) named.push_back(io::NamedMatrix{"", M});
      return io::write_transforms_json(o.out, named);
    }
    return io::write_matrices(o.out, *T);
  }
  if (a == io::FileKind::recording && b == io::FileKind::recording) {
    auto s = io::read_sequence(o.in);
    if (!s) return std::unexpected(s.error());
    return io::write_sequence(o.out, *s);
  }
  if (a == io::FileKind::camera && b == io::FileKind::camera) {
    auto c = io::read_camera_intrinsics(o.in);
    if (!c) return std::unexpected(c.error());
    return io::write_camera_intrinsics(o.out, *c);
  }
  if (a == io::FileKind::tools && b == io::FileKind::tools) {
    auto t = io::read_tool_definitions(o.in);
    if (!t) return std::unexpected(t.error());
    return io::write_tool_definitions(o.out, *t);
  }
  return fail(Errc::invalid_argument,
              fmt::format("cannot convert {} ({}) to {} ({})", o.in.string(), to_string(a), o.out.string(), to_string(b)));
}

}  // namespace

void add_convert_command(CLI::App& app, int& exit_code) {
  auto* cmd = app.add_subcommand("convert", "convert between formats of the same kind, chosen by extension");
  auto o = std::make_shared<ConvertOptions>();
  cmd->add_option("in", o->in, "input file or folder")->required();
  cmd->add_option("out", o->out, "output file")->required();
  cmd->add_flag("--ascii", o->ascii, "text STL/PLY/VTK instead of binary");
  cmd->add_flag("--ras", o->ras, "write .mrk.json in RAS (default LPS); .fcsv is always RAS");
  cmd->add_flag("--no-compress", o->no_compress, "write NRRD/MHA volumes uncompressed");
  add_common(*cmd, o->common);
  cmd->footer("Examples:\n  ignav convert ct/ ct.nrrd            # DICOM series to compressed NRRD\n"
              "  ignav convert kidney.vtk kidney.stl\n  ignav convert plan.fcsv plan.mrk.json\n"
              "  ignav convert poses/ poses.txt       # a folder of 4x4 files to one file");
  cmd->callback([o, &exit_code] {
    if (auto ok = convert(*o); !ok) {
      exit_code = report("convert", ok.error());
      return;
    }
    if (o->common.json) {
      print_json({{"in", o->in.string()}, {"out", o->out.string()}});
    } else if (!o->common.quiet) {
      fmt::print("wrote {}\n", o->out.string());
    }
  });
}

}  // namespace ignav::cli
