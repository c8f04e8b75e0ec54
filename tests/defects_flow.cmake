# Tests of the defect and flow analyses (nematic field, defects, defect
# tracking, flow, strain, kymographs, their two apps; docs/defects-and-flow.md).
# Included from tests/CMakeLists.txt.
set(_cf_df ${CMAKE_CURRENT_LIST_DIR}/unit/defects_flow)
# One executable a file, NAME from NAME.cpp.
foreach(_t test_defect_tracks test_flow test_defects test_sparse_defects test_defects_flow_e2e test_image_orientation)
  cellfield_add_test(${_t} ${_cf_df}/${_t}.cpp)
  target_include_directories(${_t} PRIVATE ${_cf_df} ${CMAKE_CURRENT_LIST_DIR}/unit/analysis)
endforeach()
# These two run the executable.
add_dependencies(test_defects_flow_e2e cellfield)
add_dependencies(test_image_orientation cellfield)
