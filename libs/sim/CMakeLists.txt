# SPDX-License-Identifier: BSD-3-Clause
ignav_add_module(sim
  SOURCES src/lego_phantom.cpp src/simulated_tracker.cpp
  PUBLIC_DEPS ignav::core Threads::Threads
  PRIVATE_DEPS fmt::fmt)
