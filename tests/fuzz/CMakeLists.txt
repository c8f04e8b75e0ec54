# libFuzzer targets for the config parser, the label-image readers (single
# files, HDF5 datasets, folders) and the trajectory reader (docs/fuzzing.md).
# Included from cmake/fuzz.cmake when CELLFIELD_FUZZ is ON.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "CELLFIELD_FUZZ needs clang (libFuzzer): configure with CC=clang CXX=clang++")
endif()
# Coverage instrumentation for every cellfield library (they all link
# cellfield_options); the fuzzer main comes with -fsanitize=fuzzer at link time.
target_compile_options(cellfield_options INTERFACE -fsanitize=fuzzer-no-link)

function(cellfield_add_fuzzer name)
  add_executable(${name} ${CMAKE_CURRENT_SOURCE_DIR}/${name}.cpp)
  target_link_libraries(${name} PRIVATE ${ARGN} cellfield_options)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
endfunction()
cellfield_add_fuzzer(fuzz_params cellfield::io cellfield::solver)
cellfield_add_fuzzer(fuzz_label_image cellfield::io)
cellfield_add_fuzzer(fuzz_label_hdf5 cellfield::io)
cellfield_add_fuzzer(fuzz_label_folder cellfield::io)
cellfield_add_fuzzer(fuzz_trajectory cellfield::io)

# The seed writer is an ordinary program (no fuzzer main).
add_executable(fuzz_make_seeds ${CMAKE_CURRENT_SOURCE_DIR}/make_seeds.cpp)
# It writes the HDF5 label-dataset seeds with the HDF5 C API itself.
target_include_directories(fuzz_make_seeds SYSTEM PRIVATE ${HDF5_INCLUDE_DIRS})
target_compile_definitions(fuzz_make_seeds PRIVATE ${HDF5_DEFINITIONS})
target_link_libraries(fuzz_make_seeds PRIVATE cellfield::io cellfield_options ${HDF5_C_LIBRARIES})
add_custom_target(fuzzers DEPENDS fuzz_params fuzz_label_image fuzz_label_hdf5 fuzz_label_folder
  fuzz_trajectory fuzz_make_seeds)
