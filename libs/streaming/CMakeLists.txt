# SPDX-License-Identifier: BSD-3-Clause
# Streaming, in two targets:
#  ignav::streaming_codec  OpenIGTLink as pure functions on bytes, tracking frames as PLUS-named
#                          TRANSFORMs, and the page's commands checked: core only, no sockets, no
#                          trackers (scripts/check-deps.sh checks its sources);
#  ignav::streaming        the network: the OpenIGTLink server and client (Boost.Asio), a Tracker fed
#                          by a remote server (PLUS, another ignav), the viewer's HTTP and WebSocket
#                          server (Beast).
# The reference library is used by the tests alone, for interop.
ignav_add_module(streaming_codec LIBRARY_ONLY
  SOURCES src/igtl.cpp src/tracking_messages.cpp src/viewer_command.cpp
  PUBLIC_DEPS ignav::core Eigen3::Eigen
  PRIVATE_DEPS fmt::fmt nlohmann_json::nlohmann_json)
ignav_add_module(streaming
  SOURCES src/listener.cpp src/igtl_server.cpp src/igtl_tracker.cpp src/web_server.cpp src/robot_server.cpp src/robot_client.cpp
  PUBLIC_DEPS ignav::core ignav::streaming_codec ignav::tracking ignav::robot Eigen3::Eigen
  PRIVATE_DEPS fmt::fmt nlohmann_json::nlohmann_json Boost::headers Threads::Threads)
# GCC 12 with the sanitizers reports -Wmaybe-uninitialized inside Boost.Beast 1.74's HTTP parser
# (a boost::optional it does initialise); it is not ours to fix, so it is silenced for the two
# files that instantiate the parser.
set_source_files_properties(src/web_server.cpp PROPERTIES COMPILE_OPTIONS -Wno-maybe-uninitialized)
