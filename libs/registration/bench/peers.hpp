// SPDX-License-Identifier: BSD-3-Clause
// The peer libraries behind plain interfaces, each in its own translation unit (PCL and Open3D
// headers stay apart from each other and from ours).
#pragma once

#include <memory>
#include <vector>

#include <Eigen/Core>

namespace peers {

struct IcpOutcome {
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();  ///< maps the traced points onto the model
  double rms_mm = 0;                                 ///< over every traced point, to its closest model point
  int iterations = 0;
};

/// PCL's IterativeClosestPoint, point-to-point; the model's k-d tree is built once and reused.
class PclIcp {
 public:
  explicit PclIcp(const std::vector<Eigen::Vector3d>& model);
  ~PclIcp();
  IcpOutcome align(const std::vector<Eigen::Vector3d>& traced, int max_iterations);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Open3D's RegistrationICP, point-to-point (it builds the target's tree on every call).
class Open3dIcp {
 public:
  explicit Open3dIcp(const std::vector<Eigen::Vector3d>& model);
  ~Open3dIcp();
  IcpOutcome align(const std::vector<Eigen::Vector3d>& traced, int max_iterations);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace peers
