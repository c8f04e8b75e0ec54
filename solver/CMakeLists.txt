# cellfield::solver — the multiphase-field solver on moving per-cell patches.
add_library(cellfield_solver
  src/config.cpp
  src/cell_patch.cpp
  src/sum_fields.cpp
  src/terms.cpp
  src/models.cpp
  src/patch_solver.cpp
  src/initial_conditions.cpp
  src/simulation.cpp
  src/implicit_step.cpp
  src/spectral_solver.cpp
  src/run.cpp
  src/memory_estimate.cpp
  src/linearized_step.cpp
  src/kernels.cpp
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
