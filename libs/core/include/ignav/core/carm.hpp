// SPDX-License-Identifier: BSD-3-Clause
// A C-arm's projective geometry, one view at a time, in the C-arm's frame ("Carm", mm): the X-ray
// source, a flat detector (the centre of its pixel (0, 0), unit vectors along increasing column and
// row, the pixel's size, the image's size), and the 3x4 projection matrix that follows. A
// radiograph is a 2D image on that detector: per pixel, the line integral of the attenuation
// along the ray from the source to the pixel's centre (dimensionless).
//
// The standard views: the isocentre at the origin, the patient's axis along z. AP (0 degrees) has
// the source posterior (+y, LPS-like) and the detector anterior; turning the source by `angle_deg`
// about z towards the patient's left gives the others (90: lateral, the source at +x, the
// patient's left); columns run along the turned x, rows along -z (the head at the top).
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "ignav/core/result.hpp"

namespace ignav {

struct CarmView {
  std::string name;
  std::string image;                  ///< the radiograph's file, as the geometry file names it
  Eigen::Vector3d source_mm = Eigen::Vector3d::Zero();
  Eigen::Vector3d detector_origin_mm = Eigen::Vector3d::Zero();  ///< the centre of pixel (0, 0)
  Eigen::Vector3d detector_u = Eigen::Vector3d::UnitX();          ///< unit, along increasing column
  Eigen::Vector3d detector_v = Eigen::Vector3d::UnitY();          ///< unit, along increasing row
  Eigen::Vector2d pixel_mm = Eigen::Vector2d::Ones();             ///< su, sv
  std::array<int, 2> size_px{0, 0};                               ///< columns, rows
};

/// invalid_argument, naming the view and the value: non-finite numbers, axes that are not unit
/// or not perpendicular (within 1e-6), a pixel size or an image size that is not positive, a
/// source within 1 mm of the detector's plane.
[[nodiscard]] Result<void> check_view(const CarmView& view);

/// The centre of pixel (column, row), in the C-arm frame.
[[nodiscard]] Eigen::Vector3d pixel_centre(const CarmView& view, double column, double row);
/// The detector's unit normal, pointing away from the source.
[[nodiscard]] Eigen::Vector3d detector_normal(const CarmView& view);

/// P with [w column, w row, w] = P [x, y, z, 1] for a point in the C-arm frame; w > 0 in front of
/// the source.
[[nodiscard]] Eigen::Matrix<double, 3, 4> projection_matrix(const CarmView& view);
/// Where a point projects (column, row); nullopt when it is not between the source's plane and
/// beyond (behind the source).
[[nodiscard]] std::optional<Eigen::Vector2d> project(const CarmView& view, const Eigen::Vector3d& p_carm);

struct StandardViewGeometry {
  double source_to_isocentre_mm = 600.0;
  double source_to_detector_mm = 1000.0;
  std::array<int, 2> size_px{512, 512};
  Eigen::Vector2d pixel_mm{0.6, 0.6};
};
/// The view at `angle_deg` about the patient's axis (0: AP, 90: lateral, anything else oblique).
[[nodiscard]] CarmView standard_view(std::string name, double angle_deg, const StandardViewGeometry& geometry = {});

/// A radiograph: values row by row (column fastest), float.
struct Radiograph {
  int columns = 0;
  int rows = 0;
  std::vector<float> values;
  [[nodiscard]] float at(int column, int row) const { return values[static_cast<std::size_t>(row) * static_cast<std::size_t>(columns) + static_cast<std::size_t>(column)]; }
};

}  // namespace ignav
