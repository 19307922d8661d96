# SPDX-License-Identifier: BSD-3-Clause
# Navigation: where the pointer's tip is in the image, whether that can be shown as current, and
# how far and which way it is from the plan (pure functions on poses); the guided workflows that
# calibrate, register and check a session with the estimators of calibration and registration; and
# the Session that ties them to a stream of tracking frames. The app runs its threads and sockets.
ignav_add_module(navigation
  SOURCES src/guidance.cpp src/workflow.cpp src/keyboard.cpp src/session.cpp
  PUBLIC_DEPS ignav::core ignav::calibration ignav::registration
  PRIVATE_DEPS ignav::imaging fmt::fmt TBB::tbb)
