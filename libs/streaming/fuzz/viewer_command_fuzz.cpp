// SPDX-License-Identifier: BSD-3-Clause
// libFuzzer target for the navigation page's commands: any bytes, as the text of a WebSocket
// message. The parser must never crash, throw, overread or hang; refusals are fine. A command it
// takes must name itself and carry values in range. Built by `make fuzz`.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "ignav/streaming/viewer_command.hpp"

namespace web = ignav::streaming::web;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  const auto command = web::parse_viewer_command(text);
  if (!command) return 0;
  if (web::command_name(*command).empty()) std::abort();
  const auto in_range = [](std::chrono::duration<double> d) { return std::isfinite(d.count()) && d.count() >= 0 && d.count() <= 60; };
  if (const auto* o = std::get_if<web::SimOccludeCommand>(&*command); o && !in_range(o->duration)) std::abort();
  if (const auto* f = std::get_if<web::SimFreezeCommand>(&*command); f && !in_range(f->duration)) std::abort();
  if (const auto* t = std::get_if<web::SimTouchCommand>(&*command); t && (!in_range(t->duration) || t->hotspot.size() > 256)) std::abort();
  return 0;
}
