# The one `cellfield` executable: thin subcommands over the libraries.
add_executable(cellfield
  main.cpp
  cmd_run.cpp
  cmd_bench.cpp
  plot.cpp
  input_options.cpp
)
target_compile_definitions(cellfield PRIVATE CELLFIELD_SCRIPTS_DIR="${PROJECT_SOURCE_DIR}/scripts")
include(${CMAKE_CURRENT_SOURCE_DIR}/analysis_apps.cmake OPTIONAL)
target_sources(cellfield PRIVATE ${CELLFIELD_ANALYSIS_APP_SOURCES})
target_link_libraries(cellfield PRIVATE cellfield::solver cellfield::io)
if(TARGET cellfield_analysis AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/cmd_analyze_cells.cpp)
  target_link_libraries(cellfield PRIVATE cellfield::analysis)
  target_compile_definitions(cellfield PRIVATE CELLFIELD_HAVE_ANALYZE_CELLS=1)
endif()
if(TARGET CLI11::CLI11)
  target_link_libraries(cellfield PRIVATE CLI11::CLI11)
endif()
