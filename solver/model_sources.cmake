# Activity models and extra energy terms, one file each (docs/models.md).
set(CELLFIELD_SOLVER_EXTRA_SOURCES
  ${CMAKE_CURRENT_LIST_DIR}/src/models/random.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/models/elongation.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/models/polar.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/models/nematic.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/models/field_init.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/terms/confinement.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/terms/area.cpp
)
