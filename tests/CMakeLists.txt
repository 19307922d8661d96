# SPDX-License-Identifier: BSD-3-Clause
# Cross-module tests that run the ignav command line as a user would.
if(IGNAV_BUILD_APPS)
  ignav_add_test(cli_tests SOURCES integration/cli_test.cpp LIBS nlohmann_json::nlohmann_json fmt::fmt opencv_imgcodecs Eigen3::Eigen ignav::streaming)
  add_dependencies(cli_tests ignav)
  target_compile_definitions(cli_tests PRIVATE IGNAV_CLI="$<TARGET_FILE:ignav>")

  # ignav navigate without a browser: read by the reference OpenIGTLink library, recorded, killed, replayed.
  find_package(OpenIGTLink REQUIRED CONFIG PATHS /usr/lib/openigtlink)
  ignav_add_test(navigate_cli_tests SOURCES integration/navigate_test.cpp LIBS nlohmann_json::nlohmann_json fmt::fmt ignav::streaming)
  add_dependencies(navigate_cli_tests ignav ignav_web)
  target_compile_definitions(navigate_cli_tests PRIVATE IGNAV_CLI="$<TARGET_FILE:ignav>" IGNAV_WEB_DIR="${IGNAV_WEB_DIR}")
  target_include_directories(navigate_cli_tests SYSTEM PRIVATE ${OpenIGTLink_INCLUDE_DIRS})
  target_link_directories(navigate_cli_tests PRIVATE ${OpenIGTLink_LIBRARY_DIRS})
  target_link_libraries(navigate_cli_tests PRIVATE ${OpenIGTLink_LIBRARIES})
endif()

add_test(NAME dependency_graph COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/check-deps.sh ${PROJECT_SOURCE_DIR})

# Packaging: install into the build tree, then build and run a find_package(ignav) consumer.
if(IGNAV_INSTALL AND NOT IGNAV_SANITIZE)  # the consumer is not built with sanitizers
  set(_prefix ${PROJECT_BINARY_DIR}/packaging/prefix)
  add_test(NAME packaging_install COMMAND ${CMAKE_COMMAND} --install ${PROJECT_BINARY_DIR} --prefix ${_prefix})
  set_tests_properties(packaging_install PROPERTIES FIXTURES_SETUP ignav_installed)
  add_test(NAME packaging_find_package
    COMMAND ${CMAKE_CTEST_COMMAND} --build-and-test ${CMAKE_CURRENT_SOURCE_DIR}/packaging/consumer
            ${PROJECT_BINARY_DIR}/packaging/consumer --build-generator ${CMAKE_GENERATOR}
            --build-options -DCMAKE_PREFIX_PATH=${_prefix} -DCMAKE_BUILD_TYPE=Release
            --test-command consumer)
  set_tests_properties(packaging_find_package PROPERTIES FIXTURES_REQUIRED ignav_installed
                       PASS_REGULAR_EXPRESSION "consumer OK")
endif()
