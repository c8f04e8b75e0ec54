# Analysis subcommands of the `cellfield` executable. Included from
# apps/CMakeLists.txt after add_executable(cellfield ...).
set(CELLFIELD_ANALYSIS_APP_SOURCES
  ${CMAKE_CURRENT_LIST_DIR}/cmd_analyze_cells.cpp
)
# The plotting script ships in the source tree (apps/plot.cpp finds it there).
# Analysis II: defects, flow, confinement.
list(APPEND CELLFIELD_ANALYSIS_APP_SOURCES
  ${CMAKE_CURRENT_LIST_DIR}/cmd_analyze_defects.cpp
  ${CMAKE_CURRENT_LIST_DIR}/cmd_analyze_flow.cpp
  ${CMAKE_CURRENT_LIST_DIR}/cmd_analyze_confinement.cpp
)
target_compile_definitions(cellfield PRIVATE CELLFIELD_HAVE_ANALYSIS_II=1)
# analyze flow writes strain.h5 with the HDF5 C library.
target_include_directories(cellfield SYSTEM PRIVATE ${HDF5_INCLUDE_DIRS})
target_link_libraries(cellfield PRIVATE ${HDF5_C_LIBRARIES})
