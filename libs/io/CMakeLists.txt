# SPDX-License-Identifier: BSD-3-Clause
# ITK stays inside src/itk_adapter.cpp: only that source gets ITK's include directories (ITK 5.2
# bundles its own Eigen; no other TU may see it), and IO objects are created explicitly, so no
# factory registration is needed.
find_package(ITK 5.2 REQUIRED COMPONENTS ITKIOGDCM ITKIONRRD ITKIOMeta ITKIONIFTI ITKIOImageBase ITKCommon)

ignav_add_module(io
  SOURCES src/text_util.cpp src/file_list.cpp src/itk_adapter.cpp src/volume_io.cpp src/nifti_encode.cpp src/mesh_io.cpp src/point_set_io.cpp
          src/transform_io.cpp src/sequence_io.cpp src/camera_io.cpp src/tool_io.cpp src/png_io.cpp
          src/file_kind.cpp src/pose_io.cpp src/plan_io.cpp src/json_values.cpp src/carm_io.cpp
  PUBLIC_DEPS ignav::core nlohmann_json::nlohmann_json
  PRIVATE_DEPS fmt::fmt ZLIB::ZLIB PkgConfig::libdeflate ${ITK_LIBRARIES})
# ITK lists /usr/include among its include directories, which breaks libstdc++'s #include_next.
set(ignav_itk_includes ${ITK_INCLUDE_DIRS})
list(REMOVE_ITEM ignav_itk_includes /usr/include)
# The adapter silences GDCM's trace (gdcm::Trace, in gdcmCommon); ITK's GDCM module found GDCM.
list(APPEND ignav_itk_includes ${ITKGDCM_INCLUDE_DIRS})
target_link_libraries(ignav_io PRIVATE gdcmCommon)
set_source_files_properties(src/itk_adapter.cpp PROPERTIES INCLUDE_DIRECTORIES "${ignav_itk_includes}")
