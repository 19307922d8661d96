// SPDX-License-Identifier: BSD-3-Clause
// Frame names, rigid and affine transforms, and the one place that spells wire names.
#pragma once

#include <compare>
#include <optional>
#include <string>
#include <string_view>

#include <Eigen/Geometry>

namespace ignav {

/// Rigid transform. T_a_b maps coordinates expressed in frame b into frame a:
///   p_a = T_a_b * p_b,   T_a_c = T_a_b * T_b_c,   T_b_a = T_a_b.inverse().
/// Translations in millimetres.
using Rigid3 = Eigen::Isometry3d;

/// Voxel index -> patient mapping (spacing and direction make it non-rigid), e.g. T_lps_ijk.
using Affine3 = Eigen::Affine3d;

/// Patient space is LPS (DICOM, ITK, ignav); 3D Slicer's files and messages are RAS. T_ras_lps
/// negates x and y, and is its own inverse (T_lps_ras). The one place the flip is written.
[[nodiscard]] const Rigid3& T_ras_lps();

struct FrameId {
  std::string name;  ///< "Tracker", "Stylus", "StylusTip", "CT"
  friend auto operator<=>(const FrameId&, const FrameId&) = default;
};

/// A transform crossing a process boundary (config, recording, OpenIGTLink).
struct FrameTransform {
  FrameId to;    ///< a in T_a_b
  FrameId from;  ///< b in T_a_b
  Rigid3 T_to_from = Rigid3::Identity();
};

/// OpenIGTLink/PLUS/Slicer spell T_tracker_probe "ProbeToTracker". Only these two functions know.
[[nodiscard]] std::string wire_name(const FrameId& to, const FrameId& from);

/// The frame of a tool's calibrated tip: "Stylus" -> "StylusTip" (so T_stylus_stylustip is the
/// wire name "StylusTipToStylus").
[[nodiscard]] FrameId tip_frame(const FrameId& tool);

/// The frames of a wire name: "StylusTipToReference" -> {to: Reference, from: StylusTip}.
/// Splits at the last "To" that leaves two capitalised, non-empty names; nullopt if none does.
struct WireFrames {
  FrameId to;
  FrameId from;
};
[[nodiscard]] std::optional<WireFrames> parse_wire_name(std::string_view name);

}  // namespace ignav
