# SPDX-License-Identifier: BSD-3-Clause
# ignav: image-guided navigation toolkit.
cmake_minimum_required(VERSION 3.24)
project(ignav VERSION 0.1.0 LANGUAGES C CXX)  # C: ITK's HDF5 lookup compiles a C probe

option(IGNAV_BUILD_TESTS "Build the tests" ${PROJECT_IS_TOP_LEVEL})
option(IGNAV_BUILD_APPS "Build the ignav command-line tool" ${PROJECT_IS_TOP_LEVEL})
option(IGNAV_INSTALL "Generate install rules" ${PROJECT_IS_TOP_LEVEL})
option(IGNAV_BUILD_BENCHMARKS "Build the Google Benchmark binaries" OFF)
option(IGNAV_BENCH_REQUIRE_PEERS "Benchmarks: fail to configure when a peer library (PCL) is missing" OFF)
option(IGNAV_WERROR "Treat warnings as errors (CI)" OFF)
option(IGNAV_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)

set(CMAKE_CXX_STANDARD 23)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)

include(GNUInstallDirs)
include(cmake/Warnings.cmake)
include(cmake/IgnavModule.cmake)

find_package(Eigen3 3.4 REQUIRED CONFIG)
find_package(fmt REQUIRED CONFIG)
find_package(nlohmann_json REQUIRED CONFIG)
find_package(ZLIB REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(libdeflate REQUIRED IMPORTED_TARGET libdeflate)  # PNG frames, decoded in one inflate
find_package(OpenCV 4.6 REQUIRED COMPONENTS core imgproc imgcodecs videoio calib3d aruco)
find_package(Threads REQUIRED)
find_package(nanoflann REQUIRED CONFIG)
find_package(TBB REQUIRED CONFIG)
find_package(Open3D REQUIRED CONFIG)
find_package(Boost 1.74 REQUIRED)

if(IGNAV_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED CONFIG)
  include(GoogleTest)
endif()
if(IGNAV_BUILD_TESTS OR IGNAV_BUILD_APPS)
  include(cmake/TestData.cmake)  # the LEGO CT: the tests' data and `navigate --demo`'s default
endif()
if(IGNAV_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED CONFIG)
endif()

foreach(module core robot xray laser io tracking sim calibration registration imaging streaming navigation tasks viewer demo experiments)
  add_subdirectory(libs/${module})
endforeach()

if(IGNAV_BUILD_APPS)
  add_subdirectory(apps/ignav)
  add_subdirectory(web)
endif()

if(IGNAV_BUILD_TESTS)
  add_subdirectory(tests)
endif()

if(IGNAV_INSTALL)
  include(CMakePackageConfigHelpers)
  install(EXPORT ignav-targets NAMESPACE ignav:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/ignav)
  configure_package_config_file(cmake/ignav-config.cmake.in ${PROJECT_BINARY_DIR}/ignav-config.cmake
    INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/ignav)
  write_basic_package_version_file(${PROJECT_BINARY_DIR}/ignav-config-version.cmake
    COMPATIBILITY SameMajorVersion)
  install(FILES ${PROJECT_BINARY_DIR}/ignav-config.cmake ${PROJECT_BINARY_DIR}/ignav-config-version.cmake
    DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/ignav)
endif()
