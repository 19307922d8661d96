// SPDX-License-Identifier: BSD-3-Clause
#include "ignav/core/scalar_type.hpp"

namespace ignav {

std::string_view to_string(ScalarType type) noexcept {
  switch (type) {
    case ScalarType::uint8: return "uint8";
    case ScalarType::int8: return "int8";
    case ScalarType::uint16: return "uint16";
    case ScalarType::int16: return "int16";
    case ScalarType::uint32: return "uint32";
    case ScalarType::int32: return "int32";
    case ScalarType::float32: return "float32";
    case ScalarType::float64: return "float64";
  }
  return "unknown";
}

std::size_t size_of(ScalarType type) noexcept {
  switch (type) {
    case ScalarType::uint8:
    case ScalarType::int8: return 1;
    case ScalarType::uint16:
    case ScalarType::int16: return 2;
    case ScalarType::uint32:
    case ScalarType::int32:
    case ScalarType::float32: return 4;
    case ScalarType::float64: return 8;
  }
  return 1;
}

}  // namespace ignav
