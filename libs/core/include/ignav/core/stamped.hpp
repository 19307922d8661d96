// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <chrono>

namespace ignav {

using Clock = std::chrono::steady_clock;

/// A value with the steady_clock time it was measured. Staleness is decided by whoever reads it,
/// against their own validity window; the value never expires by itself.
template <class T>
struct Stamped {
  T value;
  Clock::time_point stamp{};
};

}  // namespace ignav
