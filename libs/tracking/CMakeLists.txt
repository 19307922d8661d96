# SPDX-License-Identifier: BSD-3-Clause
ignav_add_module(tracking
  SOURCES src/tracker.cpp src/replay_tracker.cpp
  PUBLIC_DEPS ignav::core ignav::io ignav::sim
  PRIVATE_DEPS fmt::fmt)
