# SPDX-License-Identifier: BSD-3-Clause
ignav_add_test(viewer_tests SOURCES protocol_test.cpp protocol_samples.cpp LIBS ignav::viewer)

# The page's types against what the server writes: the samples as TypeScript, type-checked with the
# page's own compiler settings (web/tsconfig.json).
if(IGNAV_BUILD_APPS)
  add_executable(write_protocol_samples write_protocol_samples.cpp protocol_samples.cpp)
  target_link_libraries(write_protocol_samples PRIVATE ignav::viewer $<BUILD_INTERFACE:ignav_warnings>)
  set(_out ${PROJECT_BINARY_DIR}/web-protocol)
  add_test(NAME web_protocol_samples COMMAND write_protocol_samples ${_out} ${PROJECT_SOURCE_DIR}/web)
  set_tests_properties(web_protocol_samples PROPERTIES FIXTURES_SETUP web_protocol_samples)
  find_program(IGNAV_NODE NAMES node nodejs REQUIRED)
  add_test(NAME web_protocol COMMAND ${IGNAV_NODE} ${PROJECT_SOURCE_DIR}/web/node_modules/typescript/bin/tsc --noEmit -p ${_out}
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}/web)
  set_tests_properties(web_protocol PROPERTIES FIXTURES_REQUIRED web_protocol_samples)
endif()
