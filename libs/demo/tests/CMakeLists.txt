# SPDX-License-Identifier: BSD-3-Clause
ignav_add_test(demo_tests SOURCES worlds_test.cpp LIBS ignav::demo)
