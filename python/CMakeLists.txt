# The Python module `cellfield` (pybind11): the analysis library on NumPy
# arrays (docs/python.md). Built into ${CMAKE_BINARY_DIR}/python/cellfield;
# PYTHONPATH=<build>/python makes it importable.
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  # Debian's interpreter, which has numpy (a pyenv `python3` on PATH may not).
  set(Python3_EXECUTABLE /usr/bin/python3)
endif()
find_package(Python3 COMPONENTS Interpreter Development.Module QUIET)
if(Python3_FOUND)
  find_package(pybind11 CONFIG QUIET)
endif()
if(NOT Python3_FOUND OR NOT pybind11_FOUND)
  message(STATUS "cellfield: pybind11 or the Python 3 headers not found: Python module not built")
  return()
endif()
message(STATUS "cellfield: Python module for ${Python3_EXECUTABLE} (pybind11 ${pybind11_VERSION})")

# The static libraries go into a shared object.
set_target_properties(cellfield_io cellfield_analysis PROPERTIES POSITION_INDEPENDENT_CODE ON)

set(CELLFIELD_PYTHON_DIR ${CMAKE_BINARY_DIR}/python/cellfield)
pybind11_add_module(cellfield_python MODULE
  cellfield_module.cpp
  ${PROJECT_SOURCE_DIR}/apps/input_options.cpp)
set_target_properties(cellfield_python PROPERTIES
  OUTPUT_NAME _cellfield
  LIBRARY_OUTPUT_DIRECTORY ${CELLFIELD_PYTHON_DIR})
target_include_directories(cellfield_python PRIVATE ${PROJECT_SOURCE_DIR}/apps)
target_link_libraries(cellfield_python PRIVATE cellfield::analysis cellfield::io cellfield_options)
if(TARGET CLI11::CLI11)
  target_link_libraries(cellfield_python PRIVATE CLI11::CLI11)
endif()
configure_file(cellfield/__init__.py ${CELLFIELD_PYTHON_DIR}/__init__.py COPYONLY)
set(CELLFIELD_PYTHON_EXECUTABLE ${Python3_EXECUTABLE} PARENT_SCOPE)
