# SPDX-License-Identifier: BSD-3-Clause
# OpenCV stays inside the sources: public headers are Eigen only.
ignav_add_module(calibration
  SOURCES src/camera_calibration.cpp src/pivot.cpp src/hand_eye.cpp
  PUBLIC_DEPS ignav::core
  PRIVATE_DEPS fmt::fmt opencv_core opencv_calib3d)
