# SPDX-License-Identifier: BSD-3-Clause
ignav_add_test(imaging_tests SOURCES isosurface_test.cpp beads_test.cpp LIBS ignav::imaging ignav::io ignav::sim)
