// SPDX-License-Identifier: BSD-3-Clause
// NIfTI-1 written by hand (the header is 348 bytes of plain fields), so a volume can be served
// from memory without a temporary file.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>

#include <Eigen/Dense>
#include <fmt/format.h>

#include "ignav/io/volume_io.hpp"

namespace ignav::io {
namespace {

// NIfTI-1 datatype codes.
constexpr std::int16_t kUint8 = 2, kInt16 = 4, kInt32 = 8, kFloat32 = 16, kInt8 = 256, kUint16 = 512, kUint32 = 768;

template <typename T>
void put(std::string& out, std::size_t offset, T value) {
  std::memcpy(out.data() + offset, &value, sizeof value);
}

template <typename T>
void store(std::string& out, std::size_t offset, const std::vector<float>& voxels) {
  for (std::size_t n = 0; n < voxels.size(); ++n) {
    T value;
    if constexpr (std::is_floating_point_v<T>) {
      value = static_cast<T>(voxels[n]);
    } else {
      const double clamped = std::clamp(static_cast<double>(std::lround(voxels[n])), static_cast<double>(std::numeric_limits<T>::lowest()),
                                        static_cast<double>(std::numeric_limits<T>::max()));
      value = static_cast<T>(clamped);
    }
    std::memcpy(out.data() + offset + n * sizeof(T), &value, sizeof(T));
  }
}

}  // namespace

Result<std::string> encode_nifti1(const Volume& volume) {
  const auto& d = volume.dimensions;
  if (d[0] == 0 || d[1] == 0 || d[2] == 0) return fail(Errc::invalid_argument, fmt::format("the volume is empty ({} x {} x {})", d[0], d[1], d[2]));
  if (volume.voxels.size() != volume.voxel_count())
    return fail(Errc::invalid_argument, fmt::format("{} voxels for {} x {} x {}", volume.voxels.size(), d[0], d[1], d[2]));
  if (d[0] > 32767 || d[1] > 32767 || d[2] > 32767) return fail(Errc::invalid_argument, "NIfTI-1 holds at most 32767 voxels along an axis");

  std::int16_t code = kFloat32;
  std::size_t bytes = 4;
  switch (volume.stored_type) {
    case ScalarType::uint8: code = kUint8, bytes = 1; break;
    case ScalarType::int8: code = kInt8, bytes = 1; break;
    case ScalarType::uint16: code = kUint16, bytes = 2; break;
    case ScalarType::int16: code = kInt16, bytes = 2; break;
    case ScalarType::uint32: code = kUint32, bytes = 4; break;
    case ScalarType::int32: code = kInt32, bytes = 4; break;
    case ScalarType::float32:
    case ScalarType::float64: code = kFloat32, bytes = 4; break;
  }
  constexpr std::size_t kVoxOffset = 352;  // 348 header bytes and the 4-byte "no extension" flag
  std::string out(kVoxOffset + volume.voxel_count() * bytes, '\0');
  put<std::int32_t>(out, 0, 348);
  const std::int16_t dim[8] = {3, static_cast<std::int16_t>(d[0]), static_cast<std::int16_t>(d[1]), static_cast<std::int16_t>(d[2]), 1, 1, 1, 1};
  std::memcpy(out.data() + 40, dim, sizeof dim);
  put<std::int16_t>(out, 70, code);
  put<std::int16_t>(out, 72, static_cast<std::int16_t>(bytes * 8));

  const Eigen::Matrix3d ras_from_lps = T_ras_lps().linear();
  const Eigen::Matrix3d R = ras_from_lps * volume.direction;
  const Eigen::Vector3d origin = ras_from_lps * volume.origin_lps_mm;
  // qform: a rotation as a quaternion with qfac for a left-handed grid.
  Eigen::Matrix3d rotation = R;
  float qfac = 1.0f;
  if (rotation.determinant() < 0) {
    rotation.col(2) *= -1.0;
    qfac = -1.0f;
  }
  const float pixdim[8] = {qfac, static_cast<float>(volume.spacing_mm.x()), static_cast<float>(volume.spacing_mm.y()),
                           static_cast<float>(volume.spacing_mm.z()), 1, 1, 1, 1};
  std::memcpy(out.data() + 76, pixdim, sizeof pixdim);
  put<float>(out, 108, static_cast<float>(kVoxOffset));
  put<float>(out, 112, 1.0f);  // scl_slope
  put<float>(out, 116, 0.0f);  // scl_inter
  put<std::uint8_t>(out, 123, 2);  // xyzt_units: millimetres
  put<std::int16_t>(out, 252, 1);  // qform_code: scanner
  put<std::int16_t>(out, 254, 1);  // sform_code: scanner
  Eigen::Quaterniond q(rotation);
  if (q.w() < 0) q.coeffs() *= -1.0;
  put<float>(out, 256, static_cast<float>(q.x()));
  put<float>(out, 260, static_cast<float>(q.y()));
  put<float>(out, 264, static_cast<float>(q.z()));
  for (int r = 0; r < 3; ++r) put<float>(out, static_cast<std::size_t>(268 + 4 * r), static_cast<float>(origin(r)));
  const Eigen::Matrix3d scaled = R * volume.spacing_mm.asDiagonal();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) put<float>(out, static_cast<std::size_t>(280 + 16 * r + 4 * c), static_cast<float>(scaled(r, c)));
    put<float>(out, static_cast<std::size_t>(280 + 16 * r + 12), static_cast<float>(origin(r)));
  }
  std::memcpy(out.data() + 148, "ignav", 5);  // descrip
  std::memcpy(out.data() + 344, "n+1", 4);    // magic, NUL included

  switch (code) {
    case kUint8: store<std::uint8_t>(out, kVoxOffset, volume.voxels); break;
    case kInt8: store<std::int8_t>(out, kVoxOffset, volume.voxels); break;
    case kUint16: store<std::uint16_t>(out, kVoxOffset, volume.voxels); break;
    case kInt16: store<std::int16_t>(out, kVoxOffset, volume.voxels); break;
    case kUint32: store<std::uint32_t>(out, kVoxOffset, volume.voxels); break;
    case kInt32: store<std::int32_t>(out, kVoxOffset, volume.voxels); break;
    default: store<float>(out, kVoxOffset, volume.voxels); break;
  }
  return out;
}

}  // namespace ignav::io
