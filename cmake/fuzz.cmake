# libFuzzer targets (docs/fuzzing.md). Off by default; needs clang:
#   CC=clang CXX=clang++ cmake -S . -B build-fuzz -DCELLFIELD_FUZZ=ON -DCELLFIELD_SANITIZE=ON ...
# scripts/fuzz.sh does all of it.
option(CELLFIELD_FUZZ "Build the libFuzzer targets in tests/fuzz (clang only)" OFF)
if(CELLFIELD_FUZZ)
  add_subdirectory(${CMAKE_CURRENT_LIST_DIR}/../tests/fuzz ${CMAKE_BINARY_DIR}/tests/fuzz)
endif()
