include(GoogleTest)

# cellfield_add_test(NAME src...): one GoogleTest executable, each test case
# registered with ctest.
function(cellfield_add_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE cellfield::io GTest::gtest_main cellfield_options)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  if(TARGET cellfield_analysis)
    target_link_libraries(${name} PRIVATE cellfield::analysis)
  endif()
  target_compile_definitions(${name} PRIVATE
    CELLFIELD_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    CELLFIELD_SHARED_DATA="${PROJECT_SOURCE_DIR}/data"
    CELLFIELD_EXE="$<TARGET_FILE:cellfield>")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endfunction()

cellfield_add_test(test_io unit/core/test_params.cpp unit/core/test_trajectory.cpp unit/core/test_level_sets.cpp
  unit/io/test_streaming.cpp)
cellfield_add_test(test_solver
  unit/core/test_derivatives.cpp
  unit/core/test_dynamics.cpp
  unit/core/test_determinism.cpp
  unit/core/test_implicit.cpp
  unit/core/test_multigrid.cpp
  unit/core/test_patch_solvers.cpp
  unit/core/test_run_loop.cpp
  unit/core/test_config.cpp
  unit/core/test_resume_patch.cpp
  unit/core/test_patch_images.cpp
  unit/core/test_parallel.cpp)
target_link_libraries(test_solver PRIVATE cellfield::solver)
# test_multigrid.cpp and test_patch_solvers.cpp test classes private to the solver library.
target_include_directories(test_solver PRIVATE ${PROJECT_SOURCE_DIR}/solver/src)
cellfield_add_test(test_cli e2e/test_cli.cpp)
add_dependencies(test_cli cellfield)
cellfield_add_test(test_crash e2e/test_crash.cpp)
add_dependencies(test_crash cellfield)
# The signal test opens the trajectory with libhdf5 itself (as h5py would).
target_include_directories(test_crash SYSTEM PRIVATE ${HDF5_INCLUDE_DIRS})
target_include_directories(test_crash PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/unit/analysis)
target_link_libraries(test_crash PRIVATE ${HDF5_C_LIBRARIES})
cellfield_add_test(test_level_sets_e2e e2e/test_level_sets.cpp)
add_dependencies(test_level_sets_e2e cellfield)
cellfield_add_test(test_model_pipelines e2e/test_model_pipelines.cpp)
add_dependencies(test_model_pipelines cellfield)

include(${CMAKE_CURRENT_SOURCE_DIR}/analysis.cmake OPTIONAL)
target_include_directories(test_io SYSTEM PRIVATE ${HDF5_INCLUDE_DIRS})
target_link_libraries(test_io PRIVATE ${HDF5_C_LIBRARIES})
include(${CMAKE_CURRENT_SOURCE_DIR}/defects_flow.cmake OPTIONAL)
include(${CMAKE_CURRENT_SOURCE_DIR}/models.cmake OPTIONAL)
include(${CMAKE_CURRENT_SOURCE_DIR}/export.cmake OPTIONAL)
include(${CMAKE_CURRENT_SOURCE_DIR}/errors.cmake OPTIONAL)
include(${CMAKE_CURRENT_SOURCE_DIR}/python.cmake OPTIONAL)
include(${CMAKE_CURRENT_SOURCE_DIR}/reference.cmake)

# Runs under mpirun (MPI builds with an mpiexec): bitwise equality with the
# serial run, migration, resume on another process count, a failure.
if(TARGET MPI::MPI_CXX AND MPIEXEC_EXECUTABLE)
  cellfield_add_test(test_mpi mpi/test_mpi.cpp)
  add_dependencies(test_mpi cellfield)
  target_compile_definitions(test_mpi PRIVATE CELLFIELD_MPIEXEC="${MPIEXEC_EXECUTABLE}")
endif()
