// SPDX-License-Identifier: BSD-3-Clause
// MetaImage (MetaIO) and NRRD element type names, shared by the sequence reader and the volume size checks.
#pragma once

#include <optional>
#include <string_view>

#include "ignav/core/scalar_type.hpp"

namespace ignav::io::detail {

inline std::optional<ScalarType> met_type(std::string_view name) {
  if (name == "MET_UCHAR") return ScalarType::uint8;
  if (name == "MET_CHAR") return ScalarType::int8;
  if (name == "MET_USHORT") return ScalarType::uint16;
  if (name == "MET_SHORT") return ScalarType::int16;
  if (name == "MET_UINT") return ScalarType::uint32;
  if (name == "MET_INT") return ScalarType::int32;
  if (name == "MET_FLOAT") return ScalarType::float32;
  if (name == "MET_DOUBLE") return ScalarType::float64;
  return std::nullopt;
}

/// NRRD's names of the types ignav reads (teem accepts each of these spellings).
inline std::optional<ScalarType> nrrd_type(std::string_view name) {
  if (name == "uchar" || name == "unsigned char" || name == "uint8" || name == "uint8_t") return ScalarType::uint8;
  if (name == "signed char" || name == "int8" || name == "int8_t") return ScalarType::int8;
  if (name == "ushort" || name == "unsigned short" || name == "unsigned short int" || name == "uint16" || name == "uint16_t") return ScalarType::uint16;
  if (name == "short" || name == "short int" || name == "signed short" || name == "signed short int" || name == "int16" || name == "int16_t")
    return ScalarType::int16;
  if (name == "uint" || name == "unsigned int" || name == "uint32" || name == "uint32_t") return ScalarType::uint32;
  if (name == "int" || name == "signed int" || name == "int32" || name == "int32_t") return ScalarType::int32;
  if (name == "float") return ScalarType::float32;
  if (name == "double") return ScalarType::float64;
  return std::nullopt;
}

inline std::string_view met_name(ScalarType t) {
  switch (t) {
    case ScalarType::uint8: return "MET_UCHAR";
    case ScalarType::int8: return "MET_CHAR";
    case ScalarType::uint16: return "MET_USHORT";
    case ScalarType::int16: return "MET_SHORT";
    case ScalarType::uint32: return "MET_UINT";
    case ScalarType::int32: return "MET_INT";
    case ScalarType::float32: return "MET_FLOAT";
    case ScalarType::float64: return "MET_DOUBLE";
  }
  return "MET_UCHAR";
}

}  // namespace ignav::io::detail
