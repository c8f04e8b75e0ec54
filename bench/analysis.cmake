# Benchmark of the cell analysis (frames per second). Included from the top
# CMakeLists.txt. Run: ./analysis_bench [seconds per case]
add_executable(analysis_bench ${CMAKE_CURRENT_LIST_DIR}/analysis_bench.cpp)
target_include_directories(analysis_bench PRIVATE ${CMAKE_CURRENT_LIST_DIR}/../tests/unit/analysis)
target_link_libraries(analysis_bench PRIVATE cellfield::analysis cellfield::io OpenMP::OpenMP_CXX)
target_compile_definitions(analysis_bench PRIVATE
  CELLFIELD_SHARED_DATA="${CMAKE_CURRENT_LIST_DIR}/../../shared/data")
