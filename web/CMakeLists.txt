# SPDX-License-Identifier: BSD-3-Clause
# The browser viewer: TypeScript bundled by esbuild into share/ignav/web, which `ignav plan` and
# `ignav navigate` serve. Its packages come from npm with the committed lockfile (npm ci).
find_program(IGNAV_NPM npm REQUIRED)
find_program(IGNAV_NODE NAMES node nodejs REQUIRED)

set(IGNAV_WEB_DIR ${PROJECT_BINARY_DIR}/share/ignav/web CACHE INTERNAL "the bundled viewer")
set(_stamp ${CMAKE_CURRENT_SOURCE_DIR}/node_modules/.package-lock.json)
add_custom_command(OUTPUT ${_stamp}
  COMMAND ${IGNAV_NPM} ci --no-audit --no-fund --loglevel=error
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/package.json ${CMAKE_CURRENT_SOURCE_DIR}/package-lock.json
  WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}
  COMMENT "web: npm ci (the viewer's packages, as the lockfile pins them)")

file(GLOB _web_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.ts ${CMAKE_CURRENT_SOURCE_DIR}/public/*)
add_custom_command(OUTPUT ${IGNAV_WEB_DIR}/app.js
  COMMAND ${IGNAV_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/build.mjs --outdir ${IGNAV_WEB_DIR}
  DEPENDS ${_stamp} ${_web_sources} ${CMAKE_CURRENT_SOURCE_DIR}/build.mjs
  WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}
  COMMENT "web: bundling the viewer")
add_custom_target(ignav_web ALL DEPENDS ${IGNAV_WEB_DIR}/app.js)

if(IGNAV_INSTALL)
  install(DIRECTORY ${IGNAV_WEB_DIR}/ DESTINATION ${CMAKE_INSTALL_DATADIR}/ignav/web)
endif()

if(IGNAV_BUILD_TESTS)
  add_test(NAME web_typecheck COMMAND ${IGNAV_NODE} node_modules/typescript/bin/tsc --noEmit -p .
           WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  # The page's pure parts (the Canvas 2D views' geometry, the NIfTI reader) in Node.
  add_test(NAME web_units COMMAND ${IGNAV_NODE} tests/units.test.mjs WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  set_tests_properties(web_units PROPERTIES DEPENDS web_typecheck)
  # End to end in headless Chromium (Debian's), driven by playwright-core.
  find_program(IGNAV_CHROMIUM NAMES chromium chromium-browser REQUIRED)
  set(_env IGNAV=$<TARGET_FILE:ignav> IGNAV_WEB_DIR=${IGNAV_WEB_DIR} CHROMIUM=${IGNAV_CHROMIUM}
           IGNAV_TEST_DATA_DIR=${IGNAV_TEST_DATA_DIR} ARTIFACTS=${PROJECT_BINARY_DIR}/web-test-artifacts)
  add_test(NAME web_planner_e2e COMMAND ${CMAKE_COMMAND} -E env ${_env} ${IGNAV_NODE} tests/planner.e2e.mjs
           WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  add_test(NAME web_navigate_e2e COMMAND ${CMAKE_COMMAND} -E env ${_env} ${IGNAV_NODE} tests/navigate.e2e.mjs
           WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  add_test(NAME web_workflow_e2e COMMAND ${CMAKE_COMMAND} -E env ${_env} ${IGNAV_NODE} tests/workflow.e2e.mjs
           WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  add_test(NAME web_nowebgl_e2e COMMAND ${CMAKE_COMMAND} -E env ${_env} ${IGNAV_NODE} tests/nowebgl.e2e.mjs
           WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  add_test(NAME web_robot_e2e COMMAND ${CMAKE_COMMAND} -E env ${_env} ${IGNAV_NODE} tests/robot.e2e.mjs
           WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  add_test(NAME web_xray_e2e COMMAND ${CMAKE_COMMAND} -E env ${_env} ${IGNAV_NODE} tests/xray.e2e.mjs
           WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  set_tests_properties(web_planner_e2e web_navigate_e2e web_workflow_e2e web_nowebgl_e2e web_robot_e2e web_xray_e2e PROPERTIES TIMEOUT 300 RESOURCE_LOCK browser)
endif()
