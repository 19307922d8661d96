// SPDX-License-Identifier: BSD-3-Clause
#include <open3d/geometry/PointCloud.h>
#include <open3d/pipelines/registration/Registration.h>
#include <open3d/pipelines/registration/TransformationEstimation.h>
#include <open3d/utility/Logging.h>

#include "peers.hpp"

namespace peers {

struct Open3dIcp::Impl {
  open3d::geometry::PointCloud model;
};

Open3dIcp::Open3dIcp(const std::vector<Eigen::Vector3d>& model) : impl_(std::make_unique<Impl>()) {
  open3d::utility::SetVerbosityLevel(open3d::utility::VerbosityLevel::Error);
  impl_->model.points_ = model;
}
Open3dIcp::~Open3dIcp() = default;

IcpOutcome Open3dIcp::align(const std::vector<Eigen::Vector3d>& traced, int max_iterations) {
  open3d::geometry::PointCloud source;
  source.points_ = traced;
  namespace reg = open3d::pipelines::registration;
  const auto r = reg::RegistrationICP(source, impl_->model, 1e6, Eigen::Matrix4d::Identity(), reg::TransformationEstimationPointToPoint(),
                                      reg::ICPConvergenceCriteria(1e-10, 1e-10, max_iterations));
  IcpOutcome out;
  out.T = r.transformation_;
  out.rms_mm = r.inlier_rmse_;
  out.iterations = max_iterations;
  return out;
}

}  // namespace peers
