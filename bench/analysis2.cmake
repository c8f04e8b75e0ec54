# Benchmark of analysis II (frames per second of defect detection + tracking
# and of the flow analysis). Included from the top CMakeLists.txt.
# Run: ./analysis2_bench [seconds per case]
add_executable(analysis2_bench ${CMAKE_CURRENT_LIST_DIR}/analysis2_bench.cpp)
target_include_directories(analysis2_bench PRIVATE ${CMAKE_CURRENT_LIST_DIR}/../tests/unit/analysis)
target_link_libraries(analysis2_bench PRIVATE cellfield::analysis cellfield::io cellfield_options)
