# SPDX-License-Identifier: BSD-3-Clause
# Registration: Eigen in, Eigen out, no files.
ignav_add_module(registration
  SOURCES src/paired_point.cpp src/robust_paired.cpp src/dwell.cpp src/icp.cpp src/go_icp.cpp src/coverage.cpp src/monte_carlo.cpp
  PUBLIC_DEPS ignav::core
  PRIVATE_DEPS fmt::fmt nanoflann::nanoflann TBB::tbb Open3D::Open3D)
