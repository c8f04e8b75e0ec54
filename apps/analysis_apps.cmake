# Analysis subcommands of the `cellfield` executable. Included from
# apps/CMakeLists.txt after add_executable(cellfield ...).
set(CELLFIELD_ANALYSIS_APP_SOURCES
  ${CMAKE_CURRENT_LIST_DIR}/cmd_analyze_cells.cpp
)
# The plotting script ships in the source tree; the app finds it there.
target_compile_definitions(cellfield PRIVATE
  CELLFIELD_SCRIPTS_DIR="${CMAKE_CURRENT_LIST_DIR}/../scripts")
