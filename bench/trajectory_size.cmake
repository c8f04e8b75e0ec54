# Trajectory size in the full and compact level-set storages, and the compact
# round trip's error. Included from the top CMakeLists.txt.
# Run: ./trajectory_size TRAJ.h5 [OUT_PREFIX]
add_executable(trajectory_size ${CMAKE_CURRENT_LIST_DIR}/trajectory_size.cpp)
target_link_libraries(trajectory_size PRIVATE cellfield::io)
