# SPDX-License-Identifier: BSD-3-Clause
ignav_add_module(tracking
  SOURCES src/tracker.cpp src/replay_tracker.cpp src/marker_tracker.cpp src/detection.cpp src/camera_tracker.cpp src/tracker_view.cpp
    src/pose_filter.cpp src/calibration_check.cpp src/normalized_pnp.cpp src/pacing.cpp
  PUBLIC_DEPS ignav::core ignav::io opencv_core
  PRIVATE_DEPS fmt::fmt opencv_imgproc opencv_calib3d opencv_features2d opencv_aruco opencv_imgcodecs opencv_videoio)
