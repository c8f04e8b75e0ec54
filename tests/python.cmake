# pytest tests of the Python module (tests/python), one ctest entry: the
# module's tables against the command line's on the same inputs.
if(TARGET cellfield_python)
  add_test(NAME python_module
    COMMAND ${CELLFIELD_PYTHON_EXECUTABLE} -m pytest -q -p no:cacheprovider
            ${CMAKE_CURRENT_SOURCE_DIR}/python)
  set_tests_properties(python_module PROPERTIES
    TIMEOUT 600
    ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python;CELLFIELD_EXE=$<TARGET_FILE:cellfield>;OMP_NUM_THREADS=1")
endif()
