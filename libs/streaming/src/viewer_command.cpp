// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/streaming/viewer_command.hpp"

#include <algorithm>
#include <cmath>
#include <initializer_list>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

namespace ignav::streaming::web {
namespace {

using nlohmann::json;

/// A short, printable rendering of a value that came in, for error messages.
std::string shown(const json& value) {
  std::string text = value.dump(-1, ' ', true, json::error_handler_t::replace);
  if (text.size() > 60) text = text.substr(0, 57) + "...";
  return text;
}

Result<void> only_keys(const json& message, std::string_view command, std::initializer_list<std::string_view> keys) {
  for (const auto& [key, value] : message.items()) {
    if (key == "command" || std::find(keys.begin(), keys.end(), key) != keys.end()) continue;
    std::string allowed;
    for (const auto k : keys) allowed += fmt::format("{}'{}'", allowed.empty() ? "" : ", ", k);
    return fail(Errc::invalid_argument, fmt::format("command '{}': unknown field {} (it takes {})", command, shown(json(key)),
                                                    allowed.empty() ? std::string("no fields") : allowed));
  }
  return {};
}

Result<std::chrono::duration<double>> seconds_of(const json& message, std::string_view command, const ViewerCommandLimits& limits) {
  const auto it = message.find("seconds");
  if (it == message.end()) return std::chrono::duration<double>(2.0);
  const double s = it->is_number() ? it->get<double>() : std::nan("");
  if (!it->is_number() || !std::isfinite(s) || s < 0 || s > limits.max_seconds)
    return fail(Errc::invalid_argument,
                fmt::format("command '{}': 'seconds' must be a number from 0 to {:g}, got {}", command, limits.max_seconds, shown(*it)));
  return std::chrono::duration<double>(s);
}

Result<std::string> text_of(const json& message, std::string_view command, std::string_view key, bool required,
                            const ViewerCommandLimits& limits) {
  const auto it = message.find(std::string(key));
  if (it == message.end()) {
    if (required) return fail(Errc::invalid_argument, fmt::format("command '{}' needs '{}' (a string)", command, key));
    return std::string();
  }
  if (!it->is_string() || it->get_ref<const std::string&>().size() > limits.max_text_bytes)
    return fail(Errc::invalid_argument,
                fmt::format("command '{}': '{}' must be a string of at most {} bytes, got {}", command, key, limits.max_text_bytes, shown(*it)));
  return it->get<std::string>();
}

/// How deep arrays and objects nest in JSON text (outside its strings). nlohmann parses any depth
/// but prints and compares recursively, so a deep message would overflow the stack later.
std::size_t nesting_depth(std::string_view text) {
  std::size_t depth = 0, deepest = 0;
  bool in_string = false, escaped = false;
  for (const char c : text) {
    if (in_string) {
      if (escaped) escaped = false;
      else if (c == '\\') escaped = true;
      else if (c == '"') in_string = false;
    } else if (c == '"') {
      in_string = true;
    } else if (c == '[' || c == '{') {
      deepest = std::max(deepest, ++depth);
    } else if ((c == ']' || c == '}') && depth > 0) {
      --depth;
    }
  }
  return deepest;
}

Result<ViewerCommand> parse(std::string_view text, const ViewerCommandLimits& limits) {
  if (text.size() > limits.max_message_bytes)
    return fail(Errc::protocol, fmt::format("a command of {} bytes, over the {} a command may have", text.size(), limits.max_message_bytes));
  if (const std::size_t depth = nesting_depth(text); depth > limits.max_depth)
    return fail(Errc::protocol, fmt::format("the command nests {} levels deep; a command has at most {}", depth, limits.max_depth));
  const json message = json::parse(text.begin(), text.end(), nullptr, /*allow_exceptions=*/false);
  if (message.is_discarded()) return fail(Errc::protocol, "the command is not valid JSON");
  if (!message.is_object()) return fail(Errc::protocol, fmt::format("a command must be a JSON object, got {}", shown(message)));
  const auto name_it = message.find("command");
  if (name_it == message.end() || !name_it->is_string())
    return fail(Errc::protocol,
                fmt::format("a command needs 'command' (a string: workflow, sim.occlude, sim.freeze or sim.touch), got {}",
                            name_it == message.end() ? std::string("none") : shown(*name_it)));
  const std::string& name = name_it->get_ref<const std::string&>();
  if (name == "workflow") {
    if (auto ok = only_keys(message, name, {"action", "label"}); !ok) return std::unexpected(ok.error());
    auto action = text_of(message, name, "action", true, limits);
    if (!action) return std::unexpected(action.error());
    if (std::find(std::begin(kWorkflowActions), std::end(kWorkflowActions), *action) == std::end(kWorkflowActions)) {
      std::string known;
      for (const auto a : kWorkflowActions) known += fmt::format("{}{}", known.empty() ? "" : ", ", a);
      return fail(Errc::invalid_argument, fmt::format("command 'workflow': unknown action {} (known: {})", shown(json(*action)), known));
    }
    auto label = text_of(message, name, "label", false, limits);
    if (!label) return std::unexpected(label.error());
    return WorkflowCommand{std::move(*action), std::move(*label)};
  }
  if (name == "sim.occlude" || name == "sim.freeze") {
    if (auto ok = only_keys(message, name, {"seconds"}); !ok) return std::unexpected(ok.error());
    auto seconds = seconds_of(message, name, limits);
    if (!seconds) return std::unexpected(seconds.error());
    if (name == "sim.occlude") return SimOccludeCommand{*seconds};
    return SimFreezeCommand{*seconds};
  }
  if (name == "sim.touch") {
    if (auto ok = only_keys(message, name, {"hotspot", "seconds"}); !ok) return std::unexpected(ok.error());
    auto hotspot = text_of(message, name, "hotspot", true, limits);
    if (!hotspot) return std::unexpected(hotspot.error());
    auto seconds = seconds_of(message, name, limits);
    if (!seconds) return std::unexpected(seconds.error());
    return SimTouchCommand{std::move(*hotspot), *seconds};
  }
  return fail(Errc::protocol, fmt::format("unknown command {} (known: workflow, sim.occlude, sim.freeze, sim.touch)", shown(*name_it)));
}

}  // namespace

Result<ViewerCommand> parse_viewer_command(std::string_view text, const ViewerCommandLimits& limits) {
  try {
    return parse(text, limits);
  } catch (const std::exception& e) {  // nlohmann's, or memory: a bad message is never more than an error
    return fail(Errc::protocol, fmt::format("the command could not be read: {}", e.what()));
  }
}

std::string_view command_name(const ViewerCommand& command) {
  struct Name {
    std::string_view operator()(const WorkflowCommand&) const { return "workflow"; }
    std::string_view operator()(const SimOccludeCommand&) const { return "sim.occlude"; }
    std::string_view operator()(const SimFreezeCommand&) const { return "sim.freeze"; }
    std::string_view operator()(const SimTouchCommand&) const { return "sim.touch"; }
  };
  return std::visit(Name{}, command);
}

}  // namespace ignav::streaming::web
