# SPDX-License-Identifier: BSD-3-Clause
# Cross-module tests that run the ignav command line as a user would.
if(IGNAV_BUILD_APPS)
  ignav_add_test(cli_tests SOURCES integration/cli_test.cpp LIBS nlohmann_json::nlohmann_json fmt::fmt opencv_imgcodecs Eigen3::Eigen ignav::streaming ignav::io ignav::sim)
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

  # `make test-asan` compiles with flags under which GCC 12 warns where this build does not
  # (-Wmaybe-uninitialized inside <regex> once broke it, unseen). The integration tests, the files
  # with no such warning silenced, are compiled here a second time with the sanitizers' flags
  # (compiled only, never linked or run), so that the default build, and CI, catch it.
  if(NOT IGNAV_SANITIZE)
    add_library(ignav_sanitizer_compile_check OBJECT integration/cli_test.cpp integration/navigate_test.cpp)
    target_link_libraries(ignav_sanitizer_compile_check PRIVATE nlohmann_json::nlohmann_json fmt::fmt opencv_imgcodecs Eigen3::Eigen
                                                                ignav::streaming ignav::sim ignav::io GTest::gtest $<BUILD_INTERFACE:ignav_warnings>)
    target_include_directories(ignav_sanitizer_compile_check SYSTEM PRIVATE ${OpenIGTLink_INCLUDE_DIRS})
    target_compile_definitions(ignav_sanitizer_compile_check PRIVATE IGNAV_CLI="" IGNAV_WEB_DIR="" IGNAV_TEST_DATA_DIR=""
                                                                     IGNAV_TEST_DATA_SOURCE="" IGNAV_SOURCE_DIR="" IGNAV_BINARY_DIR="")
    target_compile_options(ignav_sanitizer_compile_check PRIVATE -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  endif()
endif()

add_test(NAME dependency_graph COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/check-deps.sh ${PROJECT_SOURCE_DIR})

# `make bench`'s script, every step once on tiny inputs: each benchmark binary, `ignav bench igtl`
# and the viewer in Chromium must run, answer correctly and print its ratios.
if(IGNAV_BUILD_BENCHMARKS AND IGNAV_BUILD_APPS AND NOT IGNAV_SANITIZE)
  add_test(NAME bench_script COMMAND ${CMAKE_COMMAND} -E env BENCH_SMOKE=1 bash ${PROJECT_SOURCE_DIR}/scripts/bench.sh ${PROJECT_BINARY_DIR})
  set_tests_properties(bench_script PROPERTIES TIMEOUT 600 RESOURCE_LOCK browser)
endif()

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
