# Tests of the image side of io and of the analysis library. Included from
# tests/CMakeLists.txt, which defines cellfield_add_test(NAME SOURCES...).
set(_cf_ana ${CMAKE_CURRENT_LIST_DIR}/unit/analysis)
# One executable a file, NAME from NAME.cpp, with the folder's helpers
# (synthetic.hpp, temp_dir.hpp) on the include path.
set(_cf_ana_tests test_image_io test_tables test_cell_topology test_slanted_gaps test_rim_cells test_npy
  test_figure_frame test_units test_tiff_axes test_epitools test_periodic_cells test_cell_statistics test_cell_tracks
  test_analyze_cells)
# Need the trajectory writer of cellfield::io (not built by every harness).
if(EXISTS ${PROJECT_SOURCE_DIR}/io/src/trajectory.cpp)
  list(APPEND _cf_ana_tests test_analyze_trajectory test_interaction_neighbours)
endif()
foreach(_t ${_cf_ana_tests})
  cellfield_add_test(${_t} ${_cf_ana}/${_t}.cpp)
  target_include_directories(${_t} PRIVATE ${_cf_ana})
endforeach()
add_dependencies(test_units cellfield)
target_link_libraries(test_tiff_axes PRIVATE TIFF::TIFF)

# Tests that need the real EpiTools image skip themselves when it is absent.
target_compile_definitions(test_epitools PRIVATE
  CELLFIELD_SHARED_DATA="${PROJECT_SOURCE_DIR}/data")
# Writing HDF5 inputs and sampling Gamma variates need the C libraries directly;
# the thread-count test needs OpenMP.
target_include_directories(test_image_io SYSTEM PRIVATE ${HDF5_INCLUDE_DIRS})
target_link_libraries(test_image_io PRIVATE ${HDF5_C_LIBRARIES})
target_link_libraries(test_cell_statistics PRIVATE GSL::gsl)
target_link_libraries(test_periodic_cells PRIVATE OpenMP::OpenMP_CXX)
