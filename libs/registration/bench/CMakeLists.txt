# SPDX-License-Identifier: BSD-3-Clause
# Peers in the same binary: Eigen::umeyama, PCL's and Open3D's point-to-point ICP (PCL only here:
# scripts/install-deps.sh --bench installs it).
find_package(PCL 1.13 REQUIRED COMPONENTS common kdtree search registration)
add_executable(registration_bench registration_bench.cpp pcl_peer.cpp open3d_peer.cpp ${PROJECT_SOURCE_DIR}/cmake/bench_main.cpp)
target_include_directories(registration_bench SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_compile_definitions(registration_bench PRIVATE IGNAV_TEST_DATA_SOURCE="${PROJECT_SOURCE_DIR}/tests/data")
target_link_libraries(registration_bench PRIVATE ignav::registration ignav::io benchmark::benchmark TBB::tbb Open3D::Open3D ${PCL_LIBRARIES}
                      $<BUILD_INTERFACE:ignav_warnings>)
