# VTK / ParaView export and parameter sweeps (docs/vtk.md, docs/sweeps.md). Included from the
# top-level CMakeLists.txt after add_subdirectory(apps), so the `cellfield`
# executable exists here.
#
# cellfield::vtk — VTK XML writers on plain containers (io/include/cellfield/io/vtk.hpp);
# only this library links VTK. Without VTK the executable still gets `sweep`,
# and `export-vtk` says that it was built without VTK.
find_package(VTK 9 COMPONENTS CommonCore CommonDataModel IOXML QUIET)

if(VTK_FOUND)
  add_library(cellfield_vtk ${PROJECT_SOURCE_DIR}/io/src/vtk.cpp)
  add_library(cellfield::vtk ALIAS cellfield_vtk)
  target_include_directories(cellfield_vtk PUBLIC ${PROJECT_SOURCE_DIR}/io/include)
  target_link_libraries(cellfield_vtk
    PUBLIC cellfield::io
    PRIVATE VTK::CommonCore VTK::CommonDataModel VTK::IOXML fmt::fmt)
  target_link_libraries(cellfield PRIVATE cellfield::vtk)
  target_compile_definitions(cellfield PRIVATE CELLFIELD_WITH_VTK=1)
else()
  message(STATUS "cellfield: VTK 9 not found; `cellfield export-vtk` will only report that")
endif()

target_sources(cellfield PRIVATE
  ${PROJECT_SOURCE_DIR}/apps/cmd_export_vtk.cpp
  ${PROJECT_SOURCE_DIR}/apps/cmd_sweep.cpp)
target_compile_definitions(cellfield PRIVATE CELLFIELD_HAVE_EXPORT_VTK=1)
