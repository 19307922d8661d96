// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/tracking/pacing.hpp"

#include <thread>

#include <fmt/format.h>

namespace ignav::tracking {

Result<void> wait_until(Clock::time_point due, std::chrono::milliseconds timeout) {
  if (due > Clock::now() + timeout) {
    std::this_thread::sleep_for(timeout);
    return fail(Errc::timeout, fmt::format("no frame within {} ms", timeout.count()));
  }
  std::this_thread::sleep_until(due);
  return {};
}

}  // namespace ignav::tracking
