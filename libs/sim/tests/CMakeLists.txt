# SPDX-License-Identifier: BSD-3-Clause
ignav_add_test(sim_tests SOURCES lego_phantom_test.cpp simulated_tracker_test.cpp LIBS ignav::sim)
