# The bad-input table of docs/errors.md through the executable.
# Included from tests/CMakeLists.txt. Builds its inputs with libtiff and HDF5.
cellfield_add_test(test_errors ${CMAKE_CURRENT_LIST_DIR}/e2e/test_errors.cpp)
add_dependencies(test_errors cellfield)
target_include_directories(test_errors PRIVATE ${CMAKE_CURRENT_LIST_DIR}/unit/analysis)
target_include_directories(test_errors SYSTEM PRIVATE ${HDF5_INCLUDE_DIRS})
target_link_libraries(test_errors PRIVATE ${HDF5_C_LIBRARIES} TIFF::TIFF)

# Thread-count independence of the defect and flow analyses.
cellfield_add_test(test_thread_determinism ${CMAKE_CURRENT_LIST_DIR}/unit/defects_flow/test_thread_determinism.cpp)
target_include_directories(test_thread_determinism PRIVATE ${CMAKE_CURRENT_LIST_DIR}/unit/defects_flow
  ${CMAKE_CURRENT_LIST_DIR}/unit/analysis)
target_link_libraries(test_thread_determinism PRIVATE OpenMP::OpenMP_CXX)
