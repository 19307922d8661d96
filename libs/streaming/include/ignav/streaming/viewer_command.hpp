// SPDX-License-Identifier: BSD-3-Clause
// The commands the navigation page sends over its WebSocket, as JSON text, checked in one place.
//
// The text is untrusted: any page that reached the socket, or any program, may send anything.
// parse_viewer_command checks the whole message (a JSON object, a known "command", every field's
// type and range, no unknown keys) and returns a typed command, or an error naming the field, the
// value that came and what was expected. Nothing is clamped or guessed.
//
//   {"command": "workflow", "action": "registration.start", "label": "F-2"}   label optional
//   {"command": "sim.occlude", "seconds": 3}                                 seconds optional (2)
//   {"command": "sim.freeze", "seconds": 2}
//   {"command": "sim.touch", "hotspot": "Next", "seconds": 2}
#pragma once

#include <chrono>
#include <string>
#include <string_view>
#include <variant>

#include "ignav/core/result.hpp"

namespace ignav::streaming::web {

/// A step of a guided workflow: one of kWorkflowActions, with the fiducial or target it names.
struct WorkflowCommand {
  std::string action;
  std::string label;  ///< empty when not given
};

/// Simulated world only: the pointer's markers covered, or the tracker stalled, for a while.
struct SimOccludeCommand {
  std::chrono::duration<double> duration{2.0};
};
struct SimFreezeCommand {
  std::chrono::duration<double> duration{2.0};
};
/// Simulated world only: the pointer touches a virtual keyboard's hotspot for a while.
struct SimTouchCommand {
  std::string hotspot;
  std::chrono::duration<double> duration{2.0};
};

using ViewerCommand = std::variant<WorkflowCommand, SimOccludeCommand, SimFreezeCommand, SimTouchCommand>;

/// The workflow actions the page may ask for.
inline constexpr std::string_view kWorkflowActions[] = {"pivot.start",         "pivot.finish",  "registration.start",
                                                        "registration.skip",   "registration.accept", "surface.start",
                                                        "surface.finish",      "accuracy.start", "cancel"};

struct ViewerCommandLimits {
  double max_seconds = 60.0;           ///< the longest a simulated occlusion, stall or touch may last
  std::size_t max_text_bytes = 256;    ///< label and hotspot names
  std::size_t max_message_bytes = 64u << 10;
  std::size_t max_depth = 16;  ///< arrays and objects within each other (a command needs 1 or 2)
};

/// Errc::protocol for text that is not a JSON object or names no known command; invalid_argument
/// for a field of the wrong type or out of range, or an unknown field. Never throws.
[[nodiscard]] Result<ViewerCommand> parse_viewer_command(std::string_view text, const ViewerCommandLimits& limits = {});

/// The command's name on the wire ("workflow", "sim.occlude", ...).
[[nodiscard]] std::string_view command_name(const ViewerCommand& command);

}  // namespace ignav::streaming::web
