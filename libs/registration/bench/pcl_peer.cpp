// SPDX-License-Identifier: BSD-3-Clause
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/registration/icp.h>

#include "peers.hpp"

namespace peers {

struct PclIcp::Impl {
  pcl::PointCloud<pcl::PointXYZ>::Ptr model{new pcl::PointCloud<pcl::PointXYZ>};
  pcl::IterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ> icp;
};

PclIcp::PclIcp(const std::vector<Eigen::Vector3d>& model) : impl_(std::make_unique<Impl>()) {
  for (const auto& p : model) impl_->model->push_back(pcl::PointXYZ(static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z())));
  impl_->icp.setInputTarget(impl_->model);  // the tree is built here, once
  impl_->icp.setMaxCorrespondenceDistance(1e6);
  impl_->icp.setTransformationEpsilon(1e-10);
  impl_->icp.setEuclideanFitnessEpsilon(1e-10);
}
PclIcp::~PclIcp() = default;

IcpOutcome PclIcp::align(const std::vector<Eigen::Vector3d>& traced, int max_iterations) {
  pcl::PointCloud<pcl::PointXYZ>::Ptr source(new pcl::PointCloud<pcl::PointXYZ>);
  for (const auto& p : traced) source->push_back(pcl::PointXYZ(static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z())));
  impl_->icp.setInputSource(source);
  impl_->icp.setMaximumIterations(max_iterations);
  pcl::PointCloud<pcl::PointXYZ> aligned;
  impl_->icp.align(aligned);
  IcpOutcome out;
  out.T = impl_->icp.getFinalTransformation().cast<double>();
  out.rms_mm = std::sqrt(impl_->icp.getFitnessScore());
  out.iterations = max_iterations;
  return out;
}

}  // namespace peers
