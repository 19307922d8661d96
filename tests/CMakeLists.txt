# SPDX-License-Identifier: BSD-3-Clause
# Cross-module tests that run the ignav command line as a user would.
if(IGNAV_BUILD_APPS)
  ignav_add_test(cli_tests SOURCES integration/cli_test.cpp LIBS nlohmann_json::nlohmann_json fmt::fmt)
  add_dependencies(cli_tests ignav)
  target_compile_definitions(cli_tests PRIVATE IGNAV_CLI="$<TARGET_FILE:ignav>")
endif()
