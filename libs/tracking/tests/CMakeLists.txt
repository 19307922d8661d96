# SPDX-License-Identifier: BSD-3-Clause
ignav_add_test(tracking_tests SOURCES tracker_test.cpp marker_tracker_test.cpp detection_test.cpp camera_tracker_test.cpp pose_filter_test.cpp calibration_check_test.cpp
  LIBS ignav::tracking ignav::sim opencv_imgcodecs opencv_imgproc)
