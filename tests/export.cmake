# Tests of the VTK export, the sweeps and the figures. Included from
# tests/CMakeLists.txt.
if(TARGET cellfield_vtk)
  cellfield_add_test(test_vtk_export ${CMAKE_CURRENT_LIST_DIR}/unit/vtk/test_vtk_export.cpp)
  target_link_libraries(test_vtk_export PRIVATE cellfield::vtk VTK::CommonCore VTK::CommonDataModel
    VTK::IOXML fmt::fmt)
  target_include_directories(test_vtk_export PRIVATE ${CMAKE_CURRENT_LIST_DIR}/unit/analysis)
  add_dependencies(test_vtk_export cellfield)
endif()
cellfield_add_test(test_sweep ${CMAKE_CURRENT_LIST_DIR}/e2e/test_sweep.cpp)
target_include_directories(test_sweep PRIVATE ${CMAKE_CURRENT_LIST_DIR}/unit/analysis)
add_dependencies(test_sweep cellfield)
cellfield_add_test(test_figures ${CMAKE_CURRENT_LIST_DIR}/e2e/test_figures.cpp)
target_include_directories(test_figures PRIVATE ${CMAKE_CURRENT_LIST_DIR}/unit/analysis)
add_dependencies(test_figures cellfield)
