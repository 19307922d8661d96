// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/io/mesh_io.hpp"
#include "ignav/io/point_set_io.hpp"

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <map>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "byte_cursor.hpp"
#include "text_util.hpp"

namespace ignav::io {
namespace {

using detail::ByteCursor;

// ---------------------------------------------------------------------------------------------
// Shared checks
// ---------------------------------------------------------------------------------------------

Result<void> validate(const Mesh& mesh) {
  for (std::size_t i = 0; i < mesh.points.size(); ++i) {
    if (!mesh.points[i].allFinite()) {
      return fail(Errc::invalid_argument, fmt::format("point {} has a NaN or Inf coordinate", i));
    }
  }
  const auto n = mesh.points.size();
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
    for (const auto v : mesh.triangles[t]) {
      if (v >= n) {
        return fail(Errc::invalid_argument,
                    fmt::format("triangle {} refers to point {}, but the mesh has {} points", t, v, n));
      }
    }
  }
  for (std::size_t l = 0; l < mesh.lines.size(); ++l) {
    for (const auto v : mesh.lines[l]) {
      if (v >= n) {
        return fail(Errc::invalid_argument, fmt::format("line {} refers to point {}, but the mesh has {} points", l, v, n));
      }
    }
  }
  if (!mesh.normals.empty() && mesh.normals.size() != n) {
    return fail(Errc::invalid_argument, fmt::format("{} normals for {} points", mesh.normals.size(), n));
  }
  for (const auto& s : mesh.point_scalars) {
    if (s.values.size() != n) {
      return fail(Errc::invalid_argument,
                  fmt::format("scalar array '{}' has {} values for {} points", s.name, s.values.size(), n));
    }
  }
  return {};
}

void add_polygon(Mesh& mesh, const std::vector<std::uint32_t>& polygon) {
  for (std::size_t i = 2; i < polygon.size(); ++i) mesh.triangles.push_back({polygon[0], polygon[i - 1], polygon[i]});
}

void add_strip(Mesh& mesh, const std::vector<std::uint32_t>& strip) {
  for (std::size_t i = 2; i < strip.size(); ++i) {
    if (i % 2 == 0) {
      mesh.triangles.push_back({strip[i - 2], strip[i - 1], strip[i]});
    } else {
      mesh.triangles.push_back({strip[i - 1], strip[i - 2], strip[i]});
    }
  }
}

// ---------------------------------------------------------------------------------------------
// STL
// ---------------------------------------------------------------------------------------------

class VertexWelder {
 public:
  explicit VertexWelder(Mesh& mesh) : mesh_(mesh) {}
  std::uint32_t add(const Eigen::Vector3d& p) {
    const std::array<double, 3> key{p.x(), p.y(), p.z()};
    const auto [it, inserted] = index_.try_emplace(key, static_cast<std::uint32_t>(mesh_.points.size()));
    if (inserted) mesh_.points.push_back(p);
    return it->second;
  }

 private:
  Mesh& mesh_;
  std::map<std::array<double, 3>, std::uint32_t> index_;
};

Result<Mesh> read_stl_binary(std::string_view bytes) {
  if (bytes.size() < 84) {
    return fail(Errc::io, fmt::format("binary STL is truncated: {} bytes, the header alone needs 84", bytes.size()));
  }
  std::uint32_t count = 0;
  std::memcpy(&count, bytes.data() + 80, 4);
  if (!detail::host_is_little_endian()) detail::byteswap_inplace(reinterpret_cast<char*>(&count), 4, 1);
  const std::uint64_t needed = 84ull + 50ull * count;
  if (bytes.size() < needed) {
    return fail(Errc::io, fmt::format("binary STL is truncated: it declares {} triangles ({} bytes) but has {} bytes",
                                      count, needed, bytes.size()));
  }
  Mesh mesh;
  VertexWelder welder(mesh);
  for (std::uint32_t t = 0; t < count; ++t) {
    float f[12];
    std::memcpy(f, bytes.data() + 84 + 50ull * t, sizeof(f));
    if (!detail::host_is_little_endian()) detail::byteswap_inplace(reinterpret_cast<char*>(f), 4, 12);
    std::array<std::uint32_t, 3> tri{};
    for (int v = 0; v < 3; ++v) {
      const Eigen::Vector3d p(f[3 + 3 * v], f[4 + 3 * v], f[5 + 3 * v]);
      if (!p.allFinite()) return fail(Errc::invalid_argument, fmt::format("triangle {} has a NaN or Inf vertex", t));
      tri[static_cast<std::size_t>(v)] = welder.add(p);
    }
    mesh.triangles.push_back(tri);
  }
  return mesh;
}

Result<Mesh> read_stl_ascii(std::string_view bytes) {
  ByteCursor in(bytes);
  (void)in.token();  // "solid"
  in.skip_line();    // the solid's name
  Mesh mesh;
  VertexWelder welder(mesh);
  std::vector<std::uint32_t> facet;
  for (;;) {
    const std::string_view t = in.token();
    if (t.empty()) return fail(Errc::io, "ASCII STL ends without 'endsolid' (truncated)");
    if (t == "endsolid") break;
    if (t == "vertex") {
      Eigen::Vector3d p;
      for (int d = 0; d < 3; ++d) {
        auto v = in.number("vertex coordinate");
        if (!v) return std::unexpected(v.error());
        p(d) = *v;
      }
      facet.push_back(welder.add(p));
    } else if (t == "endfacet") {
      if (facet.size() < 3) {
        return fail(Errc::invalid_argument, fmt::format("line {}: facet with {} vertices", in.line(), facet.size()));
      }
      add_polygon(mesh, facet);
      facet.clear();
    } else if (t == "normal") {
      for (int d = 0; d < 3; ++d) {
        if (auto v = in.number("normal component"); !v) return std::unexpected(v.error());
      }
    } else if (t != "facet" && t != "outer" && t != "loop" && t != "endloop") {
      return fail(Errc::invalid_argument, fmt::format("line {}: unexpected '{}' in ASCII STL", in.line(), t.substr(0, 40)));
    }
  }
  return mesh;
}

Result<Mesh> read_stl(std::string_view bytes) {
  // Binary files may also start with "solid"; the size check tells them apart.
  bool binary = true;
  if (bytes.size() >= 5 && bytes.substr(0, 5) == "solid") {
    binary = false;
    if (bytes.size() >= 84) {
      std::uint32_t count = 0;
      std::memcpy(&count, bytes.data() + 80, 4);
      binary = bytes.size() == 84ull + 50ull * count;
    }
  }
  return binary ? read_stl_binary(bytes) : read_stl_ascii(bytes);
}

std::string write_stl(const Mesh& mesh, bool binary) {
  std::string out;
  const auto normal_of = [&](const std::array<std::uint32_t, 3>& t) {
    const Eigen::Vector3d n = (mesh.points[t[1]] - mesh.points[t[0]]).cross(mesh.points[t[2]] - mesh.points[t[0]]);
    return n.norm() > 0 ? Eigen::Vector3d(n.normalized()) : Eigen::Vector3d::Zero();
  };
  if (!binary) {
    out += "solid ignav\n";
    for (const auto& t : mesh.triangles) {
      const Eigen::Vector3d n = normal_of(t);
      out += fmt::format("  facet normal {} {} {}\n    outer loop\n", n.x(), n.y(), n.z());
      for (const auto v : t) {
        const Eigen::Vector3d& p = mesh.points[v];
        out += fmt::format("      vertex {} {} {}\n", detail::format_double(p.x()), detail::format_double(p.y()),
                           detail::format_double(p.z()));
      }
      out += "    endloop\n  endfacet\n";
    }
    out += "endsolid ignav\n";
    return out;
  }
  out.assign(80, ' ');
  out.replace(0, 25, "binary STL written by ign");  // must not start with "solid"
  const auto count = static_cast<std::uint32_t>(mesh.triangles.size());
  out.append(reinterpret_cast<const char*>(&count), 4);
  for (const auto& t : mesh.triangles) {
    float f[12];
    const Eigen::Vector3d n = normal_of(t);
    for (int d = 0; d < 3; ++d) f[d] = static_cast<float>(n(d));
    for (int v = 0; v < 3; ++v) {
      for (int d = 0; d < 3; ++d) f[3 + 3 * v + d] = static_cast<float>(mesh.points[t[static_cast<std::size_t>(v)]](d));
    }
    out.append(reinterpret_cast<const char*>(f), sizeof(f));
    out.append(2, '\0');
  }
  return out;
}

// ---------------------------------------------------------------------------------------------
// PLY
// ---------------------------------------------------------------------------------------------

struct PlyType {
  std::size_t size = 0;
  bool is_float = false;
  bool is_signed = false;
};

std::optional<PlyType> ply_type(std::string_view name) {
  if (name == "char" || name == "int8") return PlyType{1, false, true};
  if (name == "uchar" || name == "uint8") return PlyType{1, false, false};
  if (name == "short" || name == "int16") return PlyType{2, false, true};
  if (name == "ushort" || name == "uint16") return PlyType{2, false, false};
  if (name == "int" || name == "int32") return PlyType{4, false, true};
  if (name == "uint" || name == "uint32") return PlyType{4, false, false};
  if (name == "float" || name == "float32") return PlyType{4, true, true};
  if (name == "double" || name == "float64") return PlyType{8, true, true};
  return std::nullopt;
}

struct PlyProperty {
  std::string name;
  PlyType type;
  bool is_list = false;
  PlyType count_type;
};

struct PlyElement {
  std::string name;
  std::size_t count = 0;
  std::vector<PlyProperty> properties;
};

enum class PlyFormat { ascii, binary_le, binary_be };

class PlyValueReader {
 public:
  PlyValueReader(ByteCursor& in, PlyFormat format) : in_(in), format_(format) {}
  Result<double> read(const PlyType& type, std::string_view what) {
    if (format_ == PlyFormat::ascii) return in_.number(what);
    auto b = in_.block(type.size, 1, format_ == PlyFormat::binary_le, what);
    if (!b) return std::unexpected(b.error());
    double v = 0;
    if (type.is_float) {
      v = type.size == 4 ? detail::load<float>(*b, 0) : detail::load<double>(*b, 0);
      if (!std::isfinite(v)) return fail(Errc::invalid_argument, fmt::format("{} is NaN or Inf", what));
    } else if (type.is_signed) {
      v = type.size == 1 ? detail::load<std::int8_t>(*b, 0)
          : type.size == 2 ? detail::load<std::int16_t>(*b, 0)
                           : detail::load<std::int32_t>(*b, 0);
    } else {
      v = type.size == 1 ? detail::load<std::uint8_t>(*b, 0)
          : type.size == 2 ? detail::load<std::uint16_t>(*b, 0)
                           : detail::load<std::uint32_t>(*b, 0);
    }
    return v;
  }

 private:
  ByteCursor& in_;
  PlyFormat format_;
};

Result<Mesh> read_ply(std::string_view bytes) {
  ByteCursor in(bytes);
  if (in.rest_of_line() != "ply") return fail(Errc::io, "not a PLY file: the first line is not 'ply'");
  PlyFormat format = PlyFormat::ascii;
  std::vector<PlyElement> elements;
  bool have_format = false;
  for (;;) {
    if (in.at_end()) return fail(Errc::io, "PLY header ends without 'end_header' (truncated)");
    const std::string_view line = detail::trim(in.rest_of_line());
    if (line == "end_header") break;
    ByteCursor words(line);
    const std::string_view key = words.token();
    if (key == "format") {
      const std::string_view f = words.token();
      if (f == "ascii") format = PlyFormat::ascii;
      else if (f == "binary_little_endian") format = PlyFormat::binary_le;
      else if (f == "binary_big_endian") format = PlyFormat::binary_be;
      else return fail(Errc::invalid_argument, fmt::format("unknown PLY format '{}'", f));
      have_format = true;
    } else if (key == "element") {
      PlyElement e;
      e.name = std::string(words.token());
      const auto count = detail::parse_int(words.token());
      if (!count || *count < 0) return fail(Errc::invalid_argument, fmt::format("PLY element '{}' has a bad count", e.name));
      e.count = static_cast<std::size_t>(*count);
      if (e.count > bytes.size()) {
        return fail(Errc::io, fmt::format("PLY element '{}' declares {} items, more than the file's {} bytes can hold",
                                          e.name, e.count, bytes.size()));
      }
      elements.push_back(std::move(e));
    } else if (key == "property") {
      if (elements.empty()) return fail(Errc::invalid_argument, "PLY property before any element");
      PlyProperty p;
      std::string_view type_name = words.token();
      if (type_name == "list") {
        p.is_list = true;
        const auto ct = ply_type(words.token());
        if (!ct || ct->is_float) return fail(Errc::invalid_argument, "PLY list count type must be an integer type");
        p.count_type = *ct;
        type_name = words.token();
      }
      const auto t = ply_type(type_name);
      if (!t) return fail(Errc::invalid_argument, fmt::format("unknown PLY property type '{}'", type_name));
      p.type = *t;
      p.name = std::string(words.token());
      elements.back().properties.push_back(std::move(p));
    } else if (key != "comment" && key != "obj_info" && !key.empty()) {
      return fail(Errc::invalid_argument, fmt::format("unexpected PLY header line '{}'", line.substr(0, 60)));
    }
  }
  if (!have_format) return fail(Errc::invalid_argument, "PLY header has no format line");

  Mesh mesh;
  PlyValueReader reader(in, format);
  for (const PlyElement& e : elements) {
    const bool is_vertex = e.name == "vertex";
    const bool is_face = e.name == "face";
    const bool is_edge = e.name == "edge";
    if (is_vertex) {
      mesh.points.resize(e.count, Eigen::Vector3d::Zero());
      bool has_normals = false;
      for (const auto& p : e.properties) {
        if (p.name == "nx" || p.name == "ny" || p.name == "nz") has_normals = true;
        else if (p.name != "x" && p.name != "y" && p.name != "z" && !p.is_list) {
          mesh.point_scalars.push_back(PointScalars{p.name, std::vector<double>(e.count, 0.0)});
        }
      }
      if (has_normals) mesh.normals.resize(e.count, Eigen::Vector3d::Zero());
    }
    for (std::size_t i = 0; i < e.count; ++i) {
      std::size_t scalar = 0;
      int edge_end = 0;
      std::array<std::uint32_t, 2> edge{};
      for (const auto& p : e.properties) {
        if (p.is_list) {
          auto n = reader.read(p.count_type, fmt::format("{} {} list size", e.name, i));
          if (!n) return std::unexpected(n.error());
          std::vector<std::uint32_t> list;
          for (std::size_t k = 0; k < static_cast<std::size_t>(*n); ++k) {
            auto v = reader.read(p.type, fmt::format("{} {} index", e.name, i));
            if (!v) return std::unexpected(v.error());
            if (*v < 0) return fail(Errc::invalid_argument, fmt::format("{} {} has a negative index {}", e.name, i, *v));
            list.push_back(static_cast<std::uint32_t>(*v));
          }
          if (is_face && (p.name == "vertex_indices" || p.name == "vertex_index")) {
            if (list.size() < 3) return fail(Errc::invalid_argument, fmt::format("face {} has {} vertices", i, list.size()));
            add_polygon(mesh, list);
          }
          continue;
        }
        auto v = reader.read(p.type, fmt::format("{} {} property {}", e.name, i, p.name));
        if (!v) return std::unexpected(v.error());
        if (is_vertex) {
          if (p.name == "x") mesh.points[i].x() = *v;
          else if (p.name == "y") mesh.points[i].y() = *v;
          else if (p.name == "z") mesh.points[i].z() = *v;
          else if (p.name == "nx") mesh.normals[i].x() = *v;
          else if (p.name == "ny") mesh.normals[i].y() = *v;
          else if (p.name == "nz") mesh.normals[i].z() = *v;
          else mesh.point_scalars[scalar++].values[i] = *v;
        } else if (is_edge && (p.name == "vertex1" || p.name == "vertex2") && edge_end < 2) {
          edge[static_cast<std::size_t>(edge_end++)] = static_cast<std::uint32_t>(*v);
        }
      }
      if (is_edge && edge_end == 2) mesh.lines.push_back({edge[0], edge[1]});
    }
  }
  return mesh;
}

template <class T>
void append_binary(std::string& out, T value) {
  out.append(reinterpret_cast<const char*>(&value), sizeof(T));
}

std::string write_ply(const Mesh& mesh, bool binary) {
  const bool normals = !mesh.normals.empty();
  std::string out = fmt::format("ply\nformat {} 1.0\ncomment written by ignav (coordinates in mm)\nelement vertex {}\n",
                                binary ? "binary_little_endian" : "ascii", mesh.points.size());
  out += "property float x\nproperty float y\nproperty float z\n";
  if (normals) out += "property float nx\nproperty float ny\nproperty float nz\n";
  for (const auto& s : mesh.point_scalars) out += fmt::format("property float {}\n", s.name);
  out += fmt::format("element face {}\nproperty list uchar int vertex_indices\n", mesh.triangles.size());
  std::size_t edge_count = 0;
  for (const auto& l : mesh.lines) edge_count += l.size() > 1 ? l.size() - 1 : 0;
  if (edge_count > 0) out += fmt::format("element edge {}\nproperty int vertex1\nproperty int vertex2\n", edge_count);
  out += "end_header\n";
  for (std::size_t i = 0; i < mesh.points.size(); ++i) {
    std::vector<float> values;
    for (int d = 0; d < 3; ++d) values.push_back(static_cast<float>(mesh.points[i](d)));
    if (normals) {
      for (int d = 0; d < 3; ++d) values.push_back(static_cast<float>(mesh.normals[i](d)));
    }
    for (const auto& s : mesh.point_scalars) values.push_back(static_cast<float>(s.values[i]));
    if (binary) {
      for (float v : values) append_binary(out, v);
    } else {
      out += fmt::format("{}\n", fmt::join(values, " "));
    }
  }
  for (const auto& t : mesh.triangles) {
    if (binary) {
      append_binary<std::uint8_t>(out, 3);
      for (auto v : t) append_binary(out, static_cast<std::int32_t>(v));
    } else {
      out += fmt::format("3 {} {} {}\n", t[0], t[1], t[2]);
    }
  }
  for (const auto& l : mesh.lines) {
    for (std::size_t k = 1; k < l.size(); ++k) {
      if (binary) {
        append_binary(out, static_cast<std::int32_t>(l[k - 1]));
        append_binary(out, static_cast<std::int32_t>(l[k]));
      } else {
        out += fmt::format("{} {}\n", l[k - 1], l[k]);
      }
    }
  }
  return out;
}

// ---------------------------------------------------------------------------------------------
// VTK legacy POLYDATA
// ---------------------------------------------------------------------------------------------

std::optional<PlyType> vtk_type(std::string_view name) {
  if (name == "bit") return std::nullopt;
  if (name == "unsigned_char") return PlyType{1, false, false};
  if (name == "char" || name == "signed_char") return PlyType{1, false, true};
  if (name == "unsigned_short") return PlyType{2, false, false};
  if (name == "short") return PlyType{2, false, true};
  if (name == "unsigned_int") return PlyType{4, false, false};
  if (name == "int" || name == "vtkIdType") return PlyType{4, false, true};
  if (name == "unsigned_long" || name == "vtktypeuint64") return PlyType{8, false, false};
  if (name == "long" || name == "vtktypeint64") return PlyType{8, false, true};
  if (name == "float") return PlyType{4, true, true};
  if (name == "double") return PlyType{8, true, true};
  return std::nullopt;
}

class VtkReader {
 public:
  explicit VtkReader(std::string_view bytes) : in_(bytes) {}

  Result<Mesh> read() {
    const std::string_view magic = in_.rest_of_line();
    if (!magic.starts_with("# vtk DataFile Version")) {
      return fail(Errc::io, "not a VTK legacy file: the first line is not '# vtk DataFile Version x.y'");
    }
    in_.skip_line();  // title
    const std::string_view encoding = detail::trim(in_.rest_of_line());
    if (encoding == "BINARY") binary_ = true;
    else if (encoding != "ASCII") return fail(Errc::invalid_argument, fmt::format("VTK encoding '{}' is neither ASCII nor BINARY", encoding));
    if (in_.token() != "DATASET") return fail(Errc::invalid_argument, "VTK file has no DATASET line");
    const std::string_view dataset = in_.token();
    if (dataset != "POLYDATA") {
      return fail(Errc::invalid_argument, fmt::format("VTK dataset is {}; only POLYDATA meshes are supported", dataset));
    }
    Mesh mesh;
    bool have_points = false;
    std::string_view attribute_owner;  // "POINT_DATA" or "CELL_DATA"
    std::size_t attribute_count = 0;
    for (;;) {
      const std::string_view key = in_.token();
      if (key.empty()) break;
      if (key == "POINTS") {
        auto n = count("POINTS count");
        if (!n) return std::unexpected(n.error());
        const auto type = vtk_type(in_.token());
        if (!type) return fail(Errc::invalid_argument, "unsupported VTK POINTS type");
        in_.skip_line();
        auto values = numbers(*type, 3 * *n, "POINTS");
        if (!values) return std::unexpected(values.error());
        mesh.points.resize(*n);
        for (std::size_t i = 0; i < *n; ++i) mesh.points[i] = Eigen::Vector3d((*values)[3 * i], (*values)[3 * i + 1], (*values)[3 * i + 2]);
        have_points = true;
      } else if (key == "VERTICES" || key == "LINES" || key == "POLYGONS" || key == "TRIANGLE_STRIPS") {
        if (!have_points) return fail(Errc::invalid_argument, fmt::format("VTK {} before POINTS", key));
        auto cells = read_cells(key);
        if (!cells) return std::unexpected(cells.error());
        for (auto& c : *cells) {
          if (key == "LINES") mesh.lines.push_back(std::move(c));
          else if (key == "POLYGONS") add_polygon(mesh, c);
          else if (key == "TRIANGLE_STRIPS") add_strip(mesh, c);
        }
      } else if (key == "POINT_DATA" || key == "CELL_DATA") {
        auto n = count("attribute count");
        if (!n) return std::unexpected(n.error());
        in_.skip_line();
        attribute_owner = key;
        attribute_count = *n;
        if (key == "POINT_DATA" && *n != mesh.points.size()) {
          return fail(Errc::invalid_argument, fmt::format("POINT_DATA {} for {} points", *n, mesh.points.size()));
        }
      } else if (key == "SCALARS" || key == "NORMALS" || key == "VECTORS" || key == "TEXTURE_COORDINATES" ||
                 key == "COLOR_SCALARS") {
        auto ok = read_attribute(key, attribute_owner == "POINT_DATA", attribute_count, mesh);
        if (!ok) return std::unexpected(ok.error());
      } else if (key == "FIELD") {
        auto ok = read_field(attribute_owner == "POINT_DATA", attribute_count, mesh);
        if (!ok) return std::unexpected(ok.error());
      } else if (key == "METADATA") {
        // Skip until an empty line (VTK 9 writes INFORMATION blocks here).
        in_.skip_line();
        while (!in_.at_end() && !detail::trim(in_.rest_of_line()).empty()) {}
      } else {
        if (in_.at_end()) {  // the keyword itself was cut off
          return fail(Errc::io, fmt::format("file is truncated at line {} ('{}')", in_.line(), key.substr(0, 40)));
        }
        return fail(Errc::invalid_argument, fmt::format("line {}: unexpected VTK keyword '{}'", in_.line(), key.substr(0, 40)));
      }
    }
    if (!have_points) return fail(Errc::io, "VTK file has no POINTS (truncated?)");
    return mesh;
  }

 private:
  Result<std::size_t> count(std::string_view what) {
    auto n = in_.integer(what);
    if (!n) return std::unexpected(n.error());
    if (*n < 0 || *n > 2'000'000'000) return fail(Errc::invalid_argument, fmt::format("{} {} is out of range", what, *n));
    return static_cast<std::size_t>(*n);
  }

  Result<std::vector<double>> numbers(const PlyType& type, std::size_t n, std::string_view what) {
    // Every value takes at least one byte in either encoding: a count beyond that is a corrupt or
    // truncated file, refused before anything is allocated for it.
    if (n > in_.remaining()) {
      return fail(Errc::io, fmt::format("file is truncated: {} declares {} values but only {} bytes remain", what, n,
                                        in_.remaining()));
    }
    std::vector<double> out(n);
    if (!binary_) {
      for (std::size_t i = 0; i < n; ++i) {
        auto v = in_.number(what);
        if (!v) return std::unexpected(v.error());
        out[i] = *v;
      }
      return out;
    }
    auto b = in_.block(type.size, n, /*file_little_endian=*/false, what);  // VTK binary is big-endian
    if (!b) return std::unexpected(b.error());
    for (std::size_t i = 0; i < n; ++i) {
      if (type.is_float) out[i] = type.size == 4 ? detail::load<float>(*b, i) : detail::load<double>(*b, i);
      else if (type.size == 1) out[i] = type.is_signed ? detail::load<std::int8_t>(*b, i) : detail::load<std::uint8_t>(*b, i);
      else if (type.size == 2) out[i] = type.is_signed ? detail::load<std::int16_t>(*b, i) : detail::load<std::uint16_t>(*b, i);
      else if (type.size == 4) out[i] = type.is_signed ? detail::load<std::int32_t>(*b, i) : detail::load<std::uint32_t>(*b, i);
      else out[i] = type.is_signed ? static_cast<double>(detail::load<std::int64_t>(*b, i)) : static_cast<double>(detail::load<std::uint64_t>(*b, i));
      if (!std::isfinite(out[i])) return fail(Errc::invalid_argument, fmt::format("{} value {} is NaN or Inf", what, i));
    }
    return out;
  }

  Result<std::vector<std::vector<std::uint32_t>>> read_cells(std::string_view key) {
    auto a = count(fmt::format("{} cell count", key));
    if (!a) return std::unexpected(a.error());
    auto b = count(fmt::format("{} size", key));
    if (!b) return std::unexpected(b.error());
    std::vector<std::vector<std::uint32_t>> cells;
    in_.skip_line();
    // File version 5.x: "KEY n_offsets n_connectivity" then OFFSETS and CONNECTIVITY arrays.
    if (in_.peek_starts_with("OFFSETS")) {
      (void)in_.token();
      const auto ot = vtk_type(in_.token());
      if (!ot) return fail(Errc::invalid_argument, "unsupported OFFSETS type");
      in_.skip_line();
      auto offsets = numbers(*ot, *a, "OFFSETS");
      if (!offsets) return std::unexpected(offsets.error());
      if (in_.token() != "CONNECTIVITY") return fail(Errc::invalid_argument, fmt::format("{}: CONNECTIVITY missing", key));
      const auto ct = vtk_type(in_.token());
      if (!ct) return fail(Errc::invalid_argument, "unsupported CONNECTIVITY type");
      in_.skip_line();
      auto conn = numbers(*ct, *b, "CONNECTIVITY");
      if (!conn) return std::unexpected(conn.error());
      for (std::size_t c = 1; c < offsets->size(); ++c) {
        const auto begin = static_cast<std::size_t>((*offsets)[c - 1]);
        const auto end = static_cast<std::size_t>((*offsets)[c]);
        if (end < begin || end > conn->size()) {
          return fail(Errc::invalid_argument, fmt::format("{} offset {} is out of range", key, end));
        }
        std::vector<std::uint32_t> cell;
        for (std::size_t k = begin; k < end; ++k) cell.push_back(static_cast<std::uint32_t>((*conn)[k]));
        cells.push_back(std::move(cell));
      }
      return cells;
    }
    // File versions up to 4.2: n cells, then n + sum(sizes) integers "k i0 ... ik-1".
    auto values = numbers(PlyType{4, false, true}, *b, key);
    if (!values) return std::unexpected(values.error());
    std::size_t i = 0;
    for (std::size_t c = 0; c < *a; ++c) {
      if (i >= values->size()) return fail(Errc::invalid_argument, fmt::format("{}: {} cells do not fit in size {}", key, *a, *b));
      const auto k = static_cast<std::size_t>((*values)[i++]);
      if (i + k > values->size()) return fail(Errc::invalid_argument, fmt::format("{}: cell {} overruns the list", key, c));
      std::vector<std::uint32_t> cell;
      for (std::size_t j = 0; j < k; ++j) {
        const double v = (*values)[i++];
        if (v < 0) return fail(Errc::invalid_argument, fmt::format("{}: cell {} has a negative index", key, c));
        cell.push_back(static_cast<std::uint32_t>(v));
      }
      cells.push_back(std::move(cell));
    }
    return cells;
  }

  Result<void> read_attribute(std::string_view key, bool for_points, std::size_t n, Mesh& mesh) {
    const std::string name(in_.token());
    const auto type = vtk_type(in_.token());
    if (!type) return fail(Errc::invalid_argument, fmt::format("unsupported VTK {} type", key));
    std::size_t components = key == "SCALARS" ? 1 : key == "TEXTURE_COORDINATES" ? 2 : 3;
    // Optional component count on the same line, then (SCALARS) an optional LOOKUP_TABLE line.
    const std::string_view rest = detail::trim(in_.rest_of_line());
    if (!rest.empty() && (key == "SCALARS" || key == "TEXTURE_COORDINATES" || key == "COLOR_SCALARS")) {
      const auto c = detail::parse_int(rest);
      if (!c || *c < 1 || *c > 4) return fail(Errc::invalid_argument, fmt::format("bad component count '{}'", rest));
      components = static_cast<std::size_t>(*c);
    }
    if (key == "SCALARS" && in_.peek_starts_with("LOOKUP_TABLE")) in_.skip_line();
    auto values = numbers(*type, n * components, name);
    if (!values) return std::unexpected(values.error());
    if (!for_points) return {};
    if (key == "NORMALS") {
      mesh.normals.resize(n);
      for (std::size_t i = 0; i < n; ++i) mesh.normals[i] = Eigen::Vector3d((*values)[3 * i], (*values)[3 * i + 1], (*values)[3 * i + 2]);
    } else if (key == "SCALARS" && components == 1) {
      mesh.point_scalars.push_back(PointScalars{name, std::move(*values)});
    }
    return {};
  }

  Result<void> read_field(bool for_points, std::size_t n, Mesh& mesh) {
    (void)in_.token();  // field name
    auto arrays = count("FIELD array count");
    if (!arrays) return std::unexpected(arrays.error());
    in_.skip_line();
    for (std::size_t a = 0; a < *arrays; ++a) {
      const std::string name(in_.token());
      auto components = count("FIELD components");
      if (!components) return std::unexpected(components.error());
      auto tuples = count("FIELD tuples");
      if (!tuples) return std::unexpected(tuples.error());
      const auto type = vtk_type(in_.token());
      if (!type) return fail(Errc::invalid_argument, fmt::format("unsupported FIELD array type for '{}'", name));
      in_.skip_line();
      auto values = numbers(*type, *components * *tuples, name);
      if (!values) return std::unexpected(values.error());
      if (for_points && *components == 1 && *tuples == n) mesh.point_scalars.push_back(PointScalars{name, std::move(*values)});
    }
    return {};
  }

  ByteCursor in_;
  bool binary_ = false;
};


template <class T>
void append_big_endian(std::string& out, T value) {
  char bytes[sizeof(T)];
  std::memcpy(bytes, &value, sizeof(T));
  if (detail::host_is_little_endian()) std::reverse(bytes, bytes + sizeof(T));
  out.append(bytes, sizeof(T));
}

std::string write_vtk(const Mesh& mesh, bool binary) {
  // Version 4.2 layout (cell counts + sizes), which every VTK, Slicer and ParaView release reads.
  std::string out = fmt::format("# vtk DataFile Version 4.2\nignav mesh (mm)\n{}\nDATASET POLYDATA\nPOINTS {} double\n",
                                binary ? "BINARY" : "ASCII", mesh.points.size());
  const auto put_doubles = [&](const std::vector<double>& values, std::size_t per_line) {
    if (binary) {
      for (double v : values) append_big_endian(out, v);
      out += "\n";
      return;
    }
    for (std::size_t i = 0; i < values.size(); ++i) {
      out += detail::format_double(values[i]);
      out += (i + 1) % per_line == 0 || i + 1 == values.size() ? "\n" : " ";
    }
  };
  std::vector<double> xyz;
  for (const auto& p : mesh.points) xyz.insert(xyz.end(), {p.x(), p.y(), p.z()});
  put_doubles(xyz, 3);
  const auto put_cells = [&](std::string_view key, const std::vector<std::vector<std::uint32_t>>& cells) {
    if (cells.empty()) return;
    std::size_t size = 0;
    for (const auto& c : cells) size += 1 + c.size();
    out += fmt::format("{} {} {}\n", key, cells.size(), size);
    for (const auto& c : cells) {
      if (binary) {
        append_big_endian(out, static_cast<std::int32_t>(c.size()));
        for (auto v : c) append_big_endian(out, static_cast<std::int32_t>(v));
      } else {
        out += fmt::format("{} {}\n", c.size(), fmt::join(c, " "));
      }
    }
    if (binary) out += "\n";
  };
  put_cells("LINES", mesh.lines);
  std::vector<std::vector<std::uint32_t>> polygons;
  for (const auto& t : mesh.triangles) polygons.push_back({t[0], t[1], t[2]});
  put_cells("POLYGONS", polygons);
  if (!mesh.normals.empty() || !mesh.point_scalars.empty()) {
    out += fmt::format("POINT_DATA {}\n", mesh.points.size());
    for (const auto& s : mesh.point_scalars) {
      out += fmt::format("SCALARS {} double 1\nLOOKUP_TABLE default\n", s.name);
      put_doubles(s.values, 9);
    }
    if (!mesh.normals.empty()) {
      out += "NORMALS Normals double\n";
      std::vector<double> n;
      for (const auto& v : mesh.normals) n.insert(n.end(), {v.x(), v.y(), v.z()});
      put_doubles(n, 3);
    }
  }
  return out;
}

// ---------------------------------------------------------------------------------------------
// OBJ
// ---------------------------------------------------------------------------------------------

/// The statements of Wavefront's OBJ format: polygonal, free-form and grouping and display ones.
bool is_obj_statement(std::string_view key) {
  static constexpr std::string_view known[] = {"v",     "vn",   "vt",       "vp",        "f",         "l",         "p",        "o",
                                               "g",     "s",    "usemtl",   "mtllib",    "cstype",    "deg",       "bmat",     "step",
                                               "curv",  "curv2", "surf",    "parm",      "trim",      "hole",      "scrv",     "sp",
                                               "end",   "con",  "mg",       "bevel",     "c_interp",  "d_interp",  "lod",      "shadow_obj",
                                               "trace_obj", "ctech", "stech", "maplib", "usemap"};
  return std::find(std::begin(known), std::end(known), key) != std::end(known);
}

Result<Mesh> read_obj(std::string_view bytes) {
  Mesh mesh;
  std::vector<Eigen::Vector3d> file_normals;
  std::vector<long long> point_normal;  // normal index per point, -1 if none
  std::size_t line_number = 0;
  const auto resolve = [&](std::string_view token, std::size_t count, std::string_view what) -> Result<std::size_t> {
    const auto v = detail::parse_int(token);
    if (!v || *v == 0) {
      return fail(Errc::invalid_argument, fmt::format("line {}: bad {} index '{}'", line_number, what, token));
    }
    const long long index = *v > 0 ? *v - 1 : static_cast<long long>(count) + *v;  // negative: relative
    if (index < 0 || static_cast<std::size_t>(index) >= count) {
      return fail(Errc::invalid_argument,
                  fmt::format("line {}: {} index {} is out of range (1..{})", line_number, what, *v, count));
    }
    return static_cast<std::size_t>(index);
  };
  for (const std::string_view raw : detail::split_lines(bytes)) {
    ++line_number;
    const std::string_view line = detail::trim(raw.substr(0, raw.find('#')));
    if (line.empty()) continue;
    ByteCursor words(line);
    const std::string_view key = words.token();
    if (key == "v" || key == "vn") {
      Eigen::Vector3d p;
      for (int d = 0; d < 3; ++d) {
        const auto v = detail::parse_double(words.token());
        if (!v) return fail(Errc::invalid_argument, fmt::format("line {}: '{}' needs three finite numbers", line_number, key));
        p(d) = *v;
      }
      if (key == "v") {
        mesh.points.push_back(p);
        point_normal.push_back(-1);
      } else {
        file_normals.push_back(p);
      }
    } else if (key == "f" || key == "l") {
      std::vector<std::uint32_t> cell;
      for (std::string_view t = words.token(); !t.empty(); t = words.token()) {
        const auto slash = t.find('/');
        auto vi = resolve(t.substr(0, slash), mesh.points.size(), "vertex");
        if (!vi) return std::unexpected(vi.error());
        cell.push_back(static_cast<std::uint32_t>(*vi));
        const auto second = slash == std::string_view::npos ? slash : t.find('/', slash + 1);
        if (second != std::string_view::npos && second + 1 < t.size()) {
          auto ni = resolve(t.substr(second + 1), file_normals.size(), "normal");
          if (!ni) return std::unexpected(ni.error());
          point_normal[*vi] = static_cast<long long>(*ni);
        }
      }
      if (key == "f") {
        if (cell.size() < 3) return fail(Errc::invalid_argument, fmt::format("line {}: a face needs 3 vertices", line_number));
        add_polygon(mesh, cell);
      } else {
        if (cell.size() < 2) return fail(Errc::invalid_argument, fmt::format("line {}: a line needs 2 vertices", line_number));
        mesh.lines.push_back(std::move(cell));
      }
    } else if (!is_obj_statement(key)) {
      // Not OBJ at all (random bytes, another format under this name): refused, not read as empty.
      std::string shown;
      for (const char c : key.substr(0, 24)) shown += std::isprint(static_cast<unsigned char>(c)) ? c : '?';
      return fail(Errc::invalid_argument, fmt::format("line {}: '{}' is not an OBJ statement (v, vn, vt, f, l, o, g, s, usemtl, ...)",
                                                      line_number, shown));
    }
    // vt, o, g, s, usemtl, mtllib and the free-form statements: not geometry we keep.
  }
  if (!file_normals.empty() &&
      std::all_of(point_normal.begin(), point_normal.end(), [](long long n) { return n >= 0; })) {
    for (const long long n : point_normal) mesh.normals.push_back(file_normals[static_cast<std::size_t>(n)]);
  }
  return mesh;
}

std::string write_obj(const Mesh& mesh) {
  std::string out = "# written by ignav (mm)\n";
  for (const auto& p : mesh.points) {
    out += fmt::format("v {} {} {}\n", detail::format_double(p.x()), detail::format_double(p.y()),
                       detail::format_double(p.z()));
  }
  for (const auto& n : mesh.normals) out += fmt::format("vn {} {} {}\n", n.x(), n.y(), n.z());
  const bool normals = !mesh.normals.empty();
  for (const auto& t : mesh.triangles) {
    if (normals) {
      out += fmt::format("f {0}//{0} {1}//{1} {2}//{2}\n", t[0] + 1, t[1] + 1, t[2] + 1);
    } else {
      out += fmt::format("f {} {} {}\n", t[0] + 1, t[1] + 1, t[2] + 1);
    }
  }
  for (const auto& l : mesh.lines) {
    out += "l";
    for (auto v : l) out += fmt::format(" {}", v + 1);
    out += "\n";
  }
  return out;
}

enum class MeshFormat { stl, ply, vtk, obj };

std::optional<MeshFormat> mesh_format(const std::filesystem::path& path) {
  const std::string s = detail::suffix(path);
  if (s == ".stl") return MeshFormat::stl;
  if (s == ".ply") return MeshFormat::ply;
  if (s == ".vtk") return MeshFormat::vtk;
  if (s == ".obj") return MeshFormat::obj;
  return std::nullopt;
}

}  // namespace

bool is_mesh_file(const std::filesystem::path& path) { return mesh_format(path).has_value(); }

Result<Mesh> read_mesh(const std::filesystem::path& path) {
  const auto format = mesh_format(path);
  if (!format) {
    return fail(Errc::invalid_argument, fmt::format("{}: unknown mesh extension '{}'; expected .stl, .ply, .vtk or .obj",
                                                    path.string(), detail::suffix(path)));
  }
  auto bytes = detail::read_file(path);
  if (!bytes) return std::unexpected(bytes.error());
  Result<Mesh> mesh = [&]() -> Result<Mesh> {
    switch (*format) {
      case MeshFormat::stl: return read_stl(*bytes);
      case MeshFormat::ply: return read_ply(*bytes);
      case MeshFormat::vtk: return VtkReader(*bytes).read();
      case MeshFormat::obj: return read_obj(*bytes);
    }
    return fail(Errc::invalid_argument, "unknown mesh format");
  }();
  if (!mesh) return fail(mesh.error(), path.string() + ": ");
  if (mesh->points.empty())
    return fail(Errc::invalid_argument, fmt::format("{}: the file holds no vertices (an empty mesh, or not a {} file)", path.string(),
                                                    detail::suffix(path)));
  if (auto ok = validate(*mesh); !ok) return fail(ok.error(), path.string() + ": ");
  return mesh;
}

Result<Mesh> read_mesh_or_points(const std::filesystem::path& path) {
  if (is_mesh_file(path) || !is_point_set_file(path)) return read_mesh(path);  // read_mesh names what it expected
  auto points = read_points(path);
  if (!points) return std::unexpected(points.error());
  if (points->empty()) return fail(Errc::invalid_argument, fmt::format("{}: the file holds no points", path.string()));
  Mesh cloud;
  cloud.points = std::move(*points);
  return cloud;
}

Result<void> write_mesh(const std::filesystem::path& path, const Mesh& mesh, const MeshWriteOptions& options) {
  const auto format = mesh_format(path);
  if (!format) {
    return fail(Errc::invalid_argument, fmt::format("{}: cannot write meshes as '{}'; use .stl, .ply, .vtk or .obj",
                                                    path.string(), detail::suffix(path)));
  }
  if (auto ok = validate(mesh); !ok) return ok;
  switch (*format) {
    case MeshFormat::stl: return detail::write_file(path, write_stl(mesh, options.binary));
    case MeshFormat::ply: return detail::write_file(path, write_ply(mesh, options.binary));
    case MeshFormat::vtk: return detail::write_file(path, write_vtk(mesh, options.binary));
    case MeshFormat::obj: return detail::write_file(path, write_obj(mesh));
  }
  return fail(Errc::invalid_argument, "unknown mesh format");
}

}  // namespace ignav::io
