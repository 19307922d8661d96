# SPDX-License-Identifier: BSD-3-Clause
# Registration: Eigen in, Eigen out, no files.
ignav_add_module(registration
  SOURCES src/paired_point.cpp src/robust_paired.cpp src/dwell.cpp src/icp.cpp src/go_icp.cpp src/coverage.cpp src/monte_carlo.cpp src/model_match.cpp src/study_baseline.cpp
  PUBLIC_DEPS ignav::core
  PRIVATE_DEPS fmt::fmt nanoflann::nanoflann TBB::tbb Open3D::Open3D)
# Go-ICP's bounds are the toolkit's hottest loop: -O3 takes about a tenth off the Go-ICP bench in the
# default (RelWithDebInfo, -O2) build.
set_source_files_properties(src/go_icp.cpp PROPERTIES COMPILE_OPTIONS "-O3")

