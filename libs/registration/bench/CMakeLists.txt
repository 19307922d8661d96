# SPDX-License-Identifier: BSD-3-Clause
# Peers in the same binary: Eigen::umeyama, PCL's and Open3D's point-to-point ICP. PCL comes only
# with `scripts/install-deps.sh --bench` (`make bench`); the bench preset requires it, other builds
# (the test build, whose CI test runs the bench script on tiny inputs) time against Open3D alone.
if(IGNAV_BENCH_REQUIRE_PEERS)
  find_package(PCL 1.13 REQUIRED COMPONENTS common kdtree search registration)
else()
  find_package(PCL 1.13 QUIET COMPONENTS common kdtree search registration)
endif()
add_executable(registration_bench registration_bench.cpp open3d_peer.cpp ${PROJECT_SOURCE_DIR}/cmake/bench_main.cpp)
target_compile_definitions(registration_bench PRIVATE IGNAV_TEST_DATA_SOURCE="${PROJECT_SOURCE_DIR}/tests/data")
target_link_libraries(registration_bench PRIVATE ignav::registration ignav::io benchmark::benchmark TBB::tbb Open3D::Open3D
                      $<BUILD_INTERFACE:ignav_warnings>)
if(PCL_FOUND)
  target_sources(registration_bench PRIVATE pcl_peer.cpp)
  target_include_directories(registration_bench SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
  target_compile_definitions(registration_bench PRIVATE IGNAV_BENCH_PCL=1)
  target_link_libraries(registration_bench PRIVATE ${PCL_LIBRARIES})
else()
  message(STATUS "registration_bench: PCL not found, its ICP peer is left out (make bench installs it)")
endif()
