# SPDX-License-Identifier: BSD-3-Clause
file(GLOB io_test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
ignav_add_test(io_tests SOURCES ${io_test_sources} LIBS ignav::io fmt::fmt opencv_core opencv_imgproc opencv_imgcodecs PkgConfig::libdeflate)
# OpenCV: cv::FileStorage (the camera files' peer) and its PNG codec (the PNG decoder's); libdeflate
# writes the hand-made PNGs
