// SPDX-License-Identifier: BSD-3-Clause
// Real-time pacing shared by the trackers that replay or simulate a clock.
#pragma once

#include <chrono>

#include "ignav/core/result.hpp"
#include "ignav/core/stamped.hpp"

namespace ignav::tracking {

/// Sleeps until `due` when that is within `timeout`; otherwise waits out the timeout and says so
/// (Errc::timeout, which leaves a tracker tracking).
[[nodiscard]] Result<void> wait_until(Clock::time_point due, std::chrono::milliseconds timeout);

}  // namespace ignav::tracking
