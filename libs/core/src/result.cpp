// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/core/result.hpp"

#include <string>

namespace ignav {

std::string_view to_string(Errc code) noexcept {
  switch (code) {
    case Errc::invalid_argument: return "invalid argument";
    case Errc::ill_conditioned: return "ill-conditioned";
    case Errc::not_found: return "not found";
    case Errc::io: return "i/o error";
    case Errc::device: return "device error";
    case Errc::protocol: return "protocol error";
    case Errc::timeout: return "timeout";
    case Errc::cancelled: return "cancelled";
  }
  return "unknown error";
}

namespace detail {
void contract_failed(const char* expr, const char* file, int line) {
  throw ContractViolation(std::string("contract violated: ") + expr + " at " + file + ":" +
                          std::to_string(line));
}
}  // namespace detail

}  // namespace ignav
