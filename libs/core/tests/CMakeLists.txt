# SPDX-License-Identifier: BSD-3-Clause
ignav_add_test(core_tests
  SOURCES rigid_test.cpp frame_graph_test.cpp frames_test.cpp
  LIBS ignav::core)
