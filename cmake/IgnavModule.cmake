# SPDX-License-Identifier: BSD-3-Clause
# ignav_add_module(<name> SOURCES ... [PUBLIC_DEPS ...] [PRIVATE_DEPS ...] [LIBRARY_ONLY] [NOT_INSTALLED])
# One static library per module: ignav::<name>, headers under include/ignav/<name>/. A module
# directory that builds a second, lower target first declares it LIBRARY_ONLY (its tests and
# benchmarks come with the directory's main target). NOT_INSTALLED: the app's own library (experiments,
# which links the peers it times against), left out of the installed package.
function(ignav_add_module name)
  cmake_parse_arguments(PARSE_ARGV 1 ARG "LIBRARY_ONLY;NOT_INSTALLED" "" "SOURCES;PUBLIC_DEPS;PRIVATE_DEPS")
  add_library(ignav_${name} ${ARG_SOURCES})
  add_library(ignav::${name} ALIAS ignav_${name})
  set_target_properties(ignav_${name} PROPERTIES EXPORT_NAME ${name} POSITION_INDEPENDENT_CODE ON)
  target_compile_features(ignav_${name} PUBLIC cxx_std_23)
  target_include_directories(ignav_${name} PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_link_libraries(ignav_${name}
    PUBLIC ${ARG_PUBLIC_DEPS}
    PRIVATE ${ARG_PRIVATE_DEPS} $<BUILD_INTERFACE:ignav_warnings>)
  if(IGNAV_INSTALL AND NOT ARG_NOT_INSTALLED)
    install(TARGETS ignav_${name} EXPORT ignav-targets)
    install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
  endif()
  if(ARG_LIBRARY_ONLY)
    return()
  endif()
  if(IGNAV_BUILD_TESTS AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/tests)
    add_subdirectory(tests)
  endif()
  if(IGNAV_BUILD_BENCHMARKS AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench)
    add_subdirectory(bench)
  endif()
endfunction()

# ignav_add_test(<name> SOURCES ... LIBS ...): one GoogleTest executable, tests discovered by ctest.
function(ignav_add_test name)
  cmake_parse_arguments(PARSE_ARGV 1 ARG "" "" "SOURCES;LIBS")
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gmock GTest::gtest_main
    $<BUILD_INTERFACE:ignav_warnings>)
  target_compile_definitions(${name} PRIVATE
    IGNAV_SOURCE_DIR="${PROJECT_SOURCE_DIR}" IGNAV_BINARY_DIR="${PROJECT_BINARY_DIR}"
    IGNAV_TEST_DATA_DIR="${IGNAV_TEST_DATA_DIR}" IGNAV_TEST_DATA_SOURCE="${IGNAV_TEST_DATA_SOURCE}")
  add_dependencies(${name} ignav_test_data)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 NO_PRETTY_VALUES PROPERTIES LABELS ${name})
endfunction()
