# SPDX-License-Identifier: BSD-3-Clause
ignav_add_test(laser_tests SOURCES stripe_test.cpp plane_test.cpp laser_calibration_test.cpp LIBS ignav::laser opencv_imgproc)
