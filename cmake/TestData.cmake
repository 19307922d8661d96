# SPDX-License-Identifier: BSD-3-Clause
# Unpacks the compressed test data into the build tree once; test executables depend on it.
set(IGNAV_TEST_DATA_SOURCE ${PROJECT_SOURCE_DIR}/tests/data)
set(IGNAV_TEST_DATA_DIR ${PROJECT_BINARY_DIR}/test-data)
set(_lego_stamp ${IGNAV_TEST_DATA_DIR}/lego_phantom_ct/.extracted)
add_custom_command(
  OUTPUT ${_lego_stamp}
  COMMAND ${CMAKE_COMMAND} -E rm -rf ${IGNAV_TEST_DATA_DIR}/lego_phantom_ct
  COMMAND ${CMAKE_COMMAND} -E make_directory ${IGNAV_TEST_DATA_DIR}/lego_phantom_ct
  COMMAND ${CMAKE_COMMAND} -E chdir ${IGNAV_TEST_DATA_DIR}/lego_phantom_ct
          ${CMAKE_COMMAND} -E tar xf ${IGNAV_TEST_DATA_SOURCE}/lego_phantom_ct/lego_phantom_ct_dicom.tar.xz
  COMMAND ${CMAKE_COMMAND} -E copy ${IGNAV_TEST_DATA_SOURCE}/lego_phantom_ct/LICENSE_sksurgeryvtk.txt
          ${IGNAV_TEST_DATA_DIR}/lego_phantom_ct/
  COMMAND ${CMAKE_COMMAND} -E touch ${_lego_stamp}
  DEPENDS ${IGNAV_TEST_DATA_SOURCE}/lego_phantom_ct/lego_phantom_ct_dicom.tar.xz
  COMMENT "Unpacking the LEGO phantom CT for tests and the demo")
add_custom_target(ignav_test_data DEPENDS ${_lego_stamp})
