# The spectrum of the implicit step's fixed-point map (docs/numerics.md, "The
# spectrum of the map"). Included from the top CMakeLists.txt.
# Run: ./map_spectrum [CONFIG] --set key=value ... --at T --tau 0.005 0.01 0.02
add_executable(map_spectrum ${CMAKE_CURRENT_LIST_DIR}/map_spectrum.cpp)
target_link_libraries(map_spectrum PRIVATE cellfield::solver)
if(TARGET CLI11::CLI11)
  target_link_libraries(map_spectrum PRIVATE CLI11::CLI11)
endif()
