# Tests of the activity models and the confinement (docs/models.md).
cellfield_add_test(test_models
  unit/models/test_model_derivatives.cpp
  unit/models/test_polar.cpp
  unit/models/test_nematic.cpp
  unit/models/test_elongation.cpp
  unit/models/test_confinement.cpp
  unit/models/test_area_drift.cpp
  unit/models/test_area_reservoir.cpp)
target_link_libraries(test_models PRIVATE cellfield::solver)
target_include_directories(test_models PRIVATE ${PROJECT_SOURCE_DIR}/solver/src ${CMAKE_CURRENT_SOURCE_DIR}/unit/core)
