# SPDX-License-Identifier: BSD-3-Clause
# The peer: ITK's threshold, connected components, relabel and centroid chain, in its own
# translation unit (itk_peer.cpp), which alone gets ITK's include directories.
find_package(ITK 5.2 REQUIRED COMPONENTS ITKThresholding ITKConnectedComponents ITKLabelMap ITKImageGrid ITKCommon)
add_executable(fiducials_bench fiducials_bench.cpp itk_peer.cpp ${PROJECT_SOURCE_DIR}/cmake/bench_main.cpp)
target_link_libraries(fiducials_bench PRIVATE ignav::imaging ignav::registration ignav::sim benchmark::benchmark ${ITK_LIBRARIES}
                      $<BUILD_INTERFACE:ignav_warnings>)
set(ignav_itk_peer_includes ${ITK_INCLUDE_DIRS})
list(REMOVE_ITEM ignav_itk_peer_includes /usr/include)  # it breaks libstdc++'s #include_next
set_source_files_properties(itk_peer.cpp PROPERTIES INCLUDE_DIRECTORIES "${ignav_itk_peer_includes}")
