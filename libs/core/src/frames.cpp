// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/core/frames.hpp"

#include <cctype>

namespace ignav {

const Rigid3& T_ras_lps() {
  static const Rigid3 T = [] {
    Rigid3 flip = Rigid3::Identity();
    flip.linear() = Eigen::Vector3d(-1, -1, 1).asDiagonal();
    return flip;
  }();
  return T;
}

std::string wire_name(const FrameId& to, const FrameId& from) { return from.name + "To" + to.name; }

FrameId tip_frame(const FrameId& tool) { return FrameId{tool.name + "Tip"}; }

std::optional<WireFrames> parse_wire_name(std::string_view name) {
  // Frame names may themselves contain "To" (e.g. "ToolTo..."), so accept a split only where the
  // part after "To" starts with an upper-case letter; prefer the last such split, as PLUS does
  // for names like "TrackerToolToReference" -> from "TrackerTool", to "Reference".
  for (std::size_t pos = name.rfind("To"); pos != std::string_view::npos;
       pos = pos == 0 ? std::string_view::npos : name.rfind("To", pos - 1)) {
    const std::string_view from = name.substr(0, pos);
    const std::string_view to = name.substr(pos + 2);
    if (!from.empty() && !to.empty() && std::isupper(static_cast<unsigned char>(to.front())) != 0) {
      return WireFrames{FrameId{std::string(to)}, FrameId{std::string(from)}};
    }
  }
  return std::nullopt;
}

}  // namespace ignav
