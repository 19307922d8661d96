# SPDX-License-Identifier: BSD-3-Clause
ignav_add_test(registration_tests SOURCES paired_point_test.cpp dwell_test.cpp icp_test.cpp procrustes_golden_test.cpp teaser_golden_test.cpp go_icp_test.cpp coverage_test.cpp monte_carlo_test.cpp model_match_test.cpp LIBS ignav::registration ignav::io ignav::sim TBB::tbb)
