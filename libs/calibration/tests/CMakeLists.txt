# SPDX-License-Identifier: BSD-3-Clause
ignav_add_test(calibration_tests SOURCES camera_calibration_test.cpp pivot_test.cpp hand_eye_test.cpp LIBS ignav::calibration ignav::io opencv_calib3d fmt::fmt)
