# SPDX-License-Identifier: BSD-3-Clause
# X-ray imaging: digitally reconstructed radiographs by ray casting through a CT (TBB), on the
# C-arm geometry of core/carm.hpp.
ignav_add_module(xray
  SOURCES src/drr.cpp src/metrics.cpp src/cmaes.cpp src/registration.cpp src/component.cpp src/component_registration.cpp src/internal.cpp
  PUBLIC_DEPS ignav::core
  PRIVATE_DEPS fmt::fmt TBB::tbb)
