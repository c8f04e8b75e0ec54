# Tests of analysis II (nematic field, defects, tracking, flow, strain,
# kymographs, the three apps). Included from tests/CMakeLists.txt.
set(_cf_a2 ${CMAKE_CURRENT_LIST_DIR}/unit/analysis2)
cellfield_add_test(test_defect_tracks ${_cf_a2}/test_defect_tracks.cpp)
cellfield_add_test(test_flow ${_cf_a2}/test_flow.cpp)
cellfield_add_test(test_defects ${_cf_a2}/test_defects.cpp)
cellfield_add_test(test_sparse_defects ${_cf_a2}/test_sparse_defects.cpp)
cellfield_add_test(test_analysis2_e2e ${_cf_a2}/test_analysis2_e2e.cpp)
add_dependencies(test_analysis2_e2e cellfield)
foreach(_t test_defects test_sparse_defects test_defect_tracks test_flow test_analysis2_e2e)
  target_include_directories(${_t} PRIVATE ${_cf_a2} ${CMAKE_CURRENT_LIST_DIR}/unit/analysis)
endforeach()
cellfield_add_test(test_image_orientation ${_cf_a2}/test_image_orientation.cpp)
target_include_directories(test_image_orientation PRIVATE ${_cf_a2} ${CMAKE_CURRENT_LIST_DIR}/unit/analysis)
