// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/core/tracking_frame.hpp"

namespace ignav {

std::string_view to_string(ToolStatus status) noexcept {
  switch (status) {
    case ToolStatus::ok: return "OK";
    case ToolStatus::missing: return "MISSING";
    case ToolStatus::out_of_view: return "OUT_OF_VIEW";
    case ToolStatus::invalid: return "INVALID";
    case ToolStatus::ambiguous: return "AMBIGUOUS";
  }
  return "INVALID";
}

}  // namespace ignav
