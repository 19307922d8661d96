# SPDX-License-Identifier: BSD-3-Clause
# Streaming: OpenIGTLink as pure functions on bytes, its server and client (Boost.Asio), and a
# Tracker fed by a remote server (PLUS, another ignav); the viewer's HTTP and WebSocket server (Beast)
# and the page's commands, checked.
# The reference library is used by the tests alone, for interop.
ignav_add_module(streaming
  SOURCES src/igtl.cpp src/igtl_server.cpp src/tracking_messages.cpp src/igtl_tracker.cpp src/web_server.cpp src/viewer_command.cpp
  PUBLIC_DEPS ignav::core ignav::tracking Eigen3::Eigen
  PRIVATE_DEPS fmt::fmt nlohmann_json::nlohmann_json Boost::headers Threads::Threads)
# GCC 12 with the sanitizers reports -Wmaybe-uninitialized inside Boost.Beast 1.74's HTTP parser
# (a boost::optional it does initialise); it is not ours to fix, so it is silenced for the two
# files that instantiate the parser.
set_source_files_properties(src/web_server.cpp PROPERTIES COMPILE_OPTIONS -Wno-maybe-uninitialized)
