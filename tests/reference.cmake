# The reference layer (docs/testing.md): short runs and analyses of fixed
# inputs compared with the small files of tests/reference/data/ at a stated
# relative tolerance. Included from tests/CMakeLists.txt.
#
#   cmake --build build --target regenerate-references
#
# rewrites every reference file (the whole suite runs with
# CELLFIELD_REGENERATE_REFERENCES=1; tests without references run as usual);
# review the diff of tests/reference/data/ before committing it.
cellfield_add_test(test_reference_analysis ${CMAKE_CURRENT_LIST_DIR}/reference/test_analysis_reference.cpp)
add_dependencies(test_reference_analysis cellfield)
target_include_directories(test_reference_analysis PRIVATE ${CMAKE_CURRENT_LIST_DIR}/unit/analysis
  ${CMAKE_CURRENT_LIST_DIR}/unit/defects_flow)

cellfield_add_test(test_reference_solver ${CMAKE_CURRENT_LIST_DIR}/reference/test_solver_reference.cpp)
target_link_libraries(test_reference_solver PRIVATE cellfield::solver)
target_include_directories(test_reference_solver PRIVATE ${CMAKE_CURRENT_LIST_DIR}/unit/models
  ${CMAKE_CURRENT_LIST_DIR}/unit/core)

add_custom_target(regenerate-references
  COMMAND ${CMAKE_COMMAND} -E env CELLFIELD_REGENERATE_REFERENCES=1 OMP_NUM_THREADS=1 OMP_WAIT_POLICY=PASSIVE
          ${CMAKE_CTEST_COMMAND} --output-on-failure -j 2
  WORKING_DIRECTORY ${CMAKE_BINARY_DIR}
  COMMENT "Rewriting tests/reference/data/ (review the diff before committing)"
  USES_TERMINAL)
