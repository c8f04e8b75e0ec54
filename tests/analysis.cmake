# Tests of the image side of io and of the analysis library. Included from
# tests/CMakeLists.txt, which defines cellfield_add_test(NAME SOURCES...).
set(_cf_ana ${CMAKE_CURRENT_LIST_DIR}/unit/analysis)
cellfield_add_test(test_image_io ${_cf_ana}/test_image_io.cpp)
cellfield_add_test(test_tables ${_cf_ana}/test_tables.cpp)
cellfield_add_test(test_cell_topology ${_cf_ana}/test_cell_topology.cpp)
cellfield_add_test(test_slanted_gaps ${_cf_ana}/test_slanted_gaps.cpp)
cellfield_add_test(test_rim_cells ${_cf_ana}/test_rim_cells.cpp)
cellfield_add_test(test_npy ${_cf_ana}/test_npy.cpp)
cellfield_add_test(test_figure_frame ${_cf_ana}/test_figure_frame.cpp)
cellfield_add_test(test_units ${_cf_ana}/test_units.cpp)
add_dependencies(test_units cellfield)
cellfield_add_test(test_tiff_axes ${_cf_ana}/test_tiff_axes.cpp)
target_link_libraries(test_tiff_axes PRIVATE TIFF::TIFF)
cellfield_add_test(test_epitools ${_cf_ana}/test_epitools.cpp)
cellfield_add_test(test_periodic_cells ${_cf_ana}/test_periodic_cells.cpp)
cellfield_add_test(test_cell_statistics ${_cf_ana}/test_cell_statistics.cpp)
cellfield_add_test(test_cell_tracks ${_cf_ana}/test_cell_tracks.cpp)
cellfield_add_test(test_analyze_cells ${_cf_ana}/test_analyze_cells.cpp)
# Needs the trajectory writer of cellfield::io (not built by every harness).
if(EXISTS ${PROJECT_SOURCE_DIR}/io/src/trajectory.cpp)
  cellfield_add_test(test_analyze_trajectory ${_cf_ana}/test_analyze_trajectory.cpp)
  target_include_directories(test_analyze_trajectory PRIVATE ${_cf_ana})
  cellfield_add_test(test_interaction_neighbours ${_cf_ana}/test_interaction_neighbours.cpp)
  target_include_directories(test_interaction_neighbours PRIVATE ${_cf_ana})
endif()

# Tests that need the real EpiTools image skip themselves when it is absent.
target_compile_definitions(test_epitools PRIVATE
  CELLFIELD_SHARED_DATA="${PROJECT_SOURCE_DIR}/data")
# Writing HDF5 inputs and sampling Gamma variates need the C libraries directly;
# the thread-count test needs OpenMP.
target_include_directories(test_image_io SYSTEM PRIVATE ${HDF5_INCLUDE_DIRS})
target_link_libraries(test_image_io PRIVATE ${HDF5_C_LIBRARIES})
target_link_libraries(test_cell_statistics PRIVATE GSL::gsl)
target_link_libraries(test_periodic_cells PRIVATE OpenMP::OpenMP_CXX)
foreach(_t test_image_io test_tables test_cell_topology test_rim_cells test_npy test_figure_frame test_units test_tiff_axes test_epitools test_periodic_cells
           test_cell_statistics test_cell_tracks test_analyze_cells)
  target_include_directories(${_t} PRIVATE ${_cf_ana})
endforeach()
