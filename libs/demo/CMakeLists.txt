# SPDX-License-Identifier: BSD-3-Clause
# The demo: the simulated worlds `ignav navigate` runs in (an optical tracker, a webcam calibrated
# first) and the scripted session that drives the navigation session's workflows through them.
ignav_add_module(demo
  SOURCES src/demo_script.cpp src/worlds.cpp
  PUBLIC_DEPS ignav::core ignav::io ignav::tracking ignav::sim ignav::navigation
  PRIVATE_DEPS ignav::calibration fmt::fmt)
