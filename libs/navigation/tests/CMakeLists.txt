# SPDX-License-Identifier: BSD-3-Clause
ignav_add_test(navigation_tests SOURCES guidance_test.cpp workflow_test.cpp keyboard_test.cpp session_test.cpp LIBS ignav::navigation ignav::io)
