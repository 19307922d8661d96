# SPDX-License-Identifier: BSD-3-Clause
find_package(CLI11 REQUIRED CONFIG)
# The reference OpenIGTLink library, the peer that `ignav bench igtl` times ours against.
find_package(OpenIGTLink REQUIRED CONFIG PATHS /usr/lib/openigtlink)
add_executable(ignav main.cpp cli.cpp info_command.cpp convert_command.cpp sim_command.cpp calibrate_command.cpp track_command.cpp print_command.cpp eval_command.cpp register_command.cpp detect_command.cpp robot_command.cpp xray_command.cpp bench_command.cpp
  plan_command.cpp viewer.cpp navigate_command.cpp laser_command.cpp)
target_link_libraries(ignav PRIVATE ignav::io ignav::sim ignav::tracking ignav::calibration ignav::registration ignav::streaming ignav::navigation ignav::viewer ignav::demo ignav::experiments ignav::tasks ignav::imaging opencv_imgcodecs opencv_imgproc CLI11::CLI11 fmt::fmt nlohmann_json::nlohmann_json TBB::tbb Boost::headers ${OpenIGTLink_LIBRARIES}
                                    $<BUILD_INTERFACE:ignav_warnings>)
target_include_directories(ignav SYSTEM PRIVATE ${OpenIGTLink_INCLUDE_DIRS})
# `ignav navigate --demo` finds its CT (extracted into the build tree) and plan (in the sources).
target_compile_definitions(ignav PRIVATE IGNAV_DEMO_CT="${PROJECT_BINARY_DIR}/test-data/lego_phantom_ct"
                                         IGNAV_DEMO_PLAN="${PROJECT_SOURCE_DIR}/data/demo/lego_plan.mrk.json"
                                         IGNAV_DEMO_KEYBOARD="${PROJECT_SOURCE_DIR}/data/demo/keyboard.json"
                                         IGNAV_DEMO_WEBCAM_TOOLS="${PROJECT_SOURCE_DIR}/data/demo/webcam_tools.json")
target_link_directories(ignav PRIVATE ${OpenIGTLink_LIBRARY_DIRS})
add_dependencies(ignav ignav_test_data)  # the demo's CT is unpacked by every build that has the app
if(IGNAV_INSTALL)
  install(TARGETS ignav)
endif()
