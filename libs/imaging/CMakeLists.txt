# SPDX-License-Identifier: BSD-3-Clause
# Imaging: algorithms on volumes: the isosurface, and metal beads (fiducials) found in a CT. VTK
# stays inside the adapter source (src/isosurface.cpp).
find_package(VTK 9.1 REQUIRED COMPONENTS CommonCore CommonDataModel FiltersCore)
ignav_add_module(imaging
  SOURCES src/isosurface.cpp src/beads.cpp
  PUBLIC_DEPS ignav::core
  PRIVATE_DEPS fmt::fmt ${VTK_LIBRARIES})
