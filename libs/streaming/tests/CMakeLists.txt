# SPDX-License-Identifier: BSD-3-Clause
# The reference library (Debian libopenigtlink-dev) is linked into the tests alone, for interop.
find_package(OpenIGTLink REQUIRED CONFIG PATHS /usr/lib/openigtlink)
ignav_add_test(streaming_tests SOURCES igtl_test.cpp igtl_interop_test.cpp igtl_server_test.cpp tracking_messages_test.cpp igtl_tracker_test.cpp web_server_test.cpp viewer_command_test.cpp robot_server_test.cpp LIBS ignav::streaming ignav::sim Boost::headers Threads::Threads)
target_include_directories(streaming_tests SYSTEM PRIVATE ${OpenIGTLink_INCLUDE_DIRS})
target_link_directories(streaming_tests PRIVATE ${OpenIGTLink_LIBRARY_DIRS})
target_link_libraries(streaming_tests PRIVATE ${OpenIGTLink_LIBRARIES})
# See ../CMakeLists.txt: Beast's parser under GCC 12 and the sanitizers.
set_source_files_properties(web_server_test.cpp PROPERTIES COMPILE_OPTIONS -Wno-maybe-uninitialized)
