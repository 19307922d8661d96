# SPDX-License-Identifier: BSD-3-Clause
# Laser triangulation: a line laser's stripe found to sub-pixel accuracy in a camera's image
# (Steger's ridge detector, or the grey-level centroid), planes fitted robustly with their
# uncertainty, and image points triangulated on the light plane.
ignav_add_module(laser
  SOURCES src/stripe.cpp src/plane.cpp src/triangulation.cpp src/laser_calibration.cpp
  PUBLIC_DEPS ignav::core opencv_core
  PRIVATE_DEPS fmt::fmt opencv_imgproc)
