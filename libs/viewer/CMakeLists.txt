# SPDX-License-Identifier: BSD-3-Clause
# The browser page's side of the server: the protocol (every message and body the page gets, whose
# TypeScript types the web_protocol test checks) and the content it loads (the CT, its surface).
ignav_add_module(viewer
  SOURCES src/protocol.cpp src/content.cpp src/planning_page.cpp src/robot_page.cpp src/xray_page.cpp
  PUBLIC_DEPS ignav::core ignav::navigation ignav::streaming ignav::tasks nlohmann_json::nlohmann_json
  PRIVATE_DEPS ignav::io ignav::imaging fmt::fmt)
