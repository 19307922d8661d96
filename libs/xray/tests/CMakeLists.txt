# SPDX-License-Identifier: BSD-3-Clause
ignav_add_test(xray_tests SOURCES drr_test.cpp carm_test.cpp metrics_test.cpp cmaes_test.cpp registration_test.cpp component_test.cpp component_registration_test.cpp LIBS ignav::xray ignav::io ignav::sim)
