// SPDX-License-Identifier: BSD-3-Clause
// Kept free of Eigen so that ITK adapter translation units can include it.
#pragma once

#include <cstddef>
#include <string_view>

namespace ignav {

/// The voxel type a file held (or should hold when written). Voxels are kept as float in memory,
/// which is exact for every 8- and 16-bit type (CT is int16).
enum class ScalarType { uint8, int8, uint16, int16, uint32, int32, float32, float64 };
[[nodiscard]] std::string_view to_string(ScalarType type) noexcept;
/// Bytes of one value of the type.
[[nodiscard]] std::size_t size_of(ScalarType type) noexcept;

}  // namespace ignav
