# SPDX-License-Identifier: BSD-3-Clause
# The peer: ITK's RayCastInterpolateImageFunction, in its own translation unit (itk_drr_peer.cpp),
# which alone gets ITK's include directories.
find_package(ITK 5.2 REQUIRED COMPONENTS ITKImageFunction ITKTransform ITKCommon)
add_executable(drr_bench drr_bench.cpp itk_drr_peer.cpp ${PROJECT_SOURCE_DIR}/cmake/bench_main.cpp)
target_link_libraries(drr_bench PRIVATE ignav::xray benchmark::benchmark TBB::tbb ${ITK_LIBRARIES} $<BUILD_INTERFACE:ignav_warnings>)
set(ignav_itk_drr_includes ${ITK_INCLUDE_DIRS})
list(REMOVE_ITEM ignav_itk_drr_includes /usr/include)  # it breaks libstdc++'s #include_next
set_source_files_properties(itk_drr_peer.cpp PROPERTIES INCLUDE_DIRECTORIES "${ignav_itk_drr_includes}")
