// SPDX-License-Identifier: BSD-3-Clause
// Result/Error for expected failures; contracts for bugs.
#pragma once

#include <expected>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>

namespace ignav {

/// What kind of expected failure happened.
enum class Errc {
  invalid_argument,  ///< the input violates what the function needs (values named in the message)
  ill_conditioned,   ///< the input is well-formed but cannot support an answer (degenerate geometry)
  not_found,         ///< a file, frame, key or device that was asked for does not exist
  io,                ///< reading or writing failed, or a file is corrupt/truncated
  device,            ///< a device (camera, tracker, robot) failed or is in the wrong state
  protocol,          ///< bytes on a wire do not follow the protocol
  timeout,           ///< nothing arrived in time
  cancelled,         ///< the caller asked the work to stop
};

[[nodiscard]] std::string_view to_string(Errc code) noexcept;

struct Error {
  Errc code;
  std::string message;  ///< what failed, with the offending values
};

template <class T>
using Result = std::expected<T, Error>;

[[nodiscard]] inline std::unexpected<Error> fail(Errc code, std::string message) {
  return std::unexpected<Error>(Error{code, std::move(message)});
}

/// Prefixes context ("reading ct.nrrd: ") onto an error while keeping its code.
[[nodiscard]] inline std::unexpected<Error> fail(const Error& cause, std::string_view context) {
  return std::unexpected<Error>(Error{cause.code, std::string(context) + cause.message});
}

/// Thrown for bugs (violated preconditions), never for runtime conditions.
struct ContractViolation : std::logic_error {
  using std::logic_error::logic_error;
};

namespace detail {
[[noreturn]] void contract_failed(const char* expr, const char* file, int line);
}  // namespace detail

}  // namespace ignav

/// Always-on precondition check for cheap conditions; throws ignav::ContractViolation.
#define IGNAV_EXPECTS(cond) \
  ((cond) ? void(0) : ::ignav::detail::contract_failed(#cond, __FILE__, __LINE__))

/// Debug-only invariant check for expensive conditions.
#ifdef NDEBUG
#define IGNAV_ASSERT(cond) ((void)0)
#else
#define IGNAV_ASSERT(cond) IGNAV_EXPECTS(cond)
#endif
