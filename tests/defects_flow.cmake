# Tests of the defect and flow analyses (nematic field, defects, defect
# tracking, flow, strain, kymographs, their two apps; docs/defects-and-flow.md).
# Included from tests/CMakeLists.txt.
set(_cf_df ${CMAKE_CURRENT_LIST_DIR}/unit/defects_flow)
cellfield_add_test(test_defect_tracks ${_cf_df}/test_defect_tracks.cpp)
cellfield_add_test(test_flow ${_cf_df}/test_flow.cpp)
cellfield_add_test(test_defects ${_cf_df}/test_defects.cpp)
cellfield_add_test(test_sparse_defects ${_cf_df}/test_sparse_defects.cpp)
cellfield_add_test(test_defects_flow_e2e ${_cf_df}/test_defects_flow_e2e.cpp)
add_dependencies(test_defects_flow_e2e cellfield)
foreach(_t test_defects test_sparse_defects test_defect_tracks test_flow test_defects_flow_e2e)
  target_include_directories(${_t} PRIVATE ${_cf_df} ${CMAKE_CURRENT_LIST_DIR}/unit/analysis)
endforeach()
cellfield_add_test(test_image_orientation ${_cf_df}/test_image_orientation.cpp)
target_include_directories(test_image_orientation PRIVATE ${_cf_df} ${CMAKE_CURRENT_LIST_DIR}/unit/analysis)
add_dependencies(test_image_orientation cellfield)
