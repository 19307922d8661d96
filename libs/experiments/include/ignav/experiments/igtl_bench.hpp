// SPDX-License-Identifier: BSD-3-Clause
// `ignav bench igtl`: OpenIGTLink latency, throughput and many clients, ours against the reference
// library (the peer), in one process on loopback.
#pragma once

#include <nlohmann/json.hpp>

#include "ignav/core/result.hpp"

namespace ignav::experiments {

struct IgtlBenchOptions {
  std::size_t messages = 5000;  ///< latency: messages at rate_hz
  double rate_hz = 1000;
  std::size_t flood = 200000;   ///< throughput: messages sent as fast as possible
  int clients = 10;
  double clients_rate_hz = 100;
  double clients_seconds = 5;
};

[[nodiscard]] Result<nlohmann::json> run_igtl_bench(const IgtlBenchOptions& options);

}  // namespace ignav::experiments
