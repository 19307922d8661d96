// SPDX-License-Identifier: BSD-3-Clause
// Every message of the page's protocol with every optional part filled, written by the real
// encoders: the web_protocol test type-checks them against web/src/protocol.ts, and the unit tests
// read them too.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace ignav::viewer::testing {

struct Sample {
  std::string name;  ///< a TypeScript identifier
  std::string type;  ///< the protocol.ts type it must satisfy
  nlohmann::json message;
};

/// A state with the pointer shown (every field set), one from a live Session before it is
/// registered, a demo's status, a plan, and a refusal.
[[nodiscard]] std::vector<Sample> protocol_samples();

}  // namespace ignav::viewer::testing
