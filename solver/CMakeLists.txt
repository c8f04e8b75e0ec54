# cellfield::solver — the multiphase-field solver on moving per-cell patches.
add_library(cellfield_solver
  src/config.cpp
  src/cell_patch.cpp
  src/sum_fields.cpp
  src/terms.cpp
  src/models.cpp
  src/fft_plans.cpp
  src/patch_solver.cpp
  src/initial_conditions.cpp
  src/simulation.cpp
  src/simulation_sums.cpp
  src/simulation_state.cpp
  src/stabilized_step.cpp
  src/images.cpp
  src/implicit_step.cpp
  src/map_spectrum.cpp
  src/spectral_solver.cpp
  src/multigrid.cpp
  src/run.cpp
  src/memory_estimate.cpp
  src/linearized_step.cpp
  src/kernels.cpp
  src/parallel/comm.cpp
  src/parallel/decomposition.cpp
  src/parallel/halo.cpp
  src/parallel/output.cpp
  src/parallel/distributed.cpp
)
# The hot loops only: -ffast-math lets GCC use glibc's vectorised log/exp.
set_source_files_properties(src/kernels.cpp PROPERTIES COMPILE_OPTIONS "-ffast-math;-fopenmp-simd")
include(${CMAKE_CURRENT_SOURCE_DIR}/model_sources.cmake OPTIONAL)
target_sources(cellfield_solver PRIVATE ${CELLFIELD_SOLVER_EXTRA_SOURCES})
add_library(cellfield::solver ALIAS cellfield_solver)
target_include_directories(cellfield_solver PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(cellfield_solver
  PUBLIC cellfield::io Eigen3::Eigen PkgConfig::FFTW3 OpenMP::OpenMP_CXX
  PRIVATE cellfield_options)

# MPI (docs/parallel.md): on when found, unless -DCELLFIELD_MPI=OFF. Only
# src/parallel/comm_mpi.cpp includes mpi.h; without it the build is serial.
if(CELLFIELD_MPI AND MPI_CXX_FOUND)
  target_sources(cellfield_solver PRIVATE src/parallel/comm_mpi.cpp)
  target_link_libraries(cellfield_solver PRIVATE MPI::MPI_CXX)
  target_compile_definitions(cellfield_solver PUBLIC CELLFIELD_HAVE_MPI=1)
endif()
