# Tests of analysis II (nematic field, defects, tracking, flow, strain,
# kymographs, the three apps). Included from tests/CMakeLists.txt.
set(_cf_a2 ${CMAKE_CURRENT_LIST_DIR}/unit/analysis2)
cellfield_add_test(test_defect_tracks ${_cf_a2}/test_defect_tracks.cpp)
cellfield_add_test(test_flow ${_cf_a2}/test_flow.cpp)
cellfield_add_test(test_defects ${_cf_a2}/test_defects.cpp)
foreach(_t test_defects test_defect_tracks test_flow)
  target_include_directories(${_t} PRIVATE ${_cf_a2} ${CMAKE_CURRENT_LIST_DIR}/unit/analysis)
endforeach()
