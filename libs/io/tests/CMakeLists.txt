# SPDX-License-Identifier: BSD-3-Clause
file(GLOB io_test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
ignav_add_test(io_tests SOURCES ${io_test_sources} LIBS ignav::io fmt::fmt opencv_core)  # opencv_core: cv::FileStorage, the camera files' peer
