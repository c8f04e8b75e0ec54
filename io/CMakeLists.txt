# cellfield::io — the contract between the modules: parameters, frames,
# trajectories, label images, tables.
add_library(cellfield_io
  src/params.cpp
  src/trajectory.cpp
  src/hdf5_util.cpp
  src/folder_lock.cpp
  src/sweep.cpp
  src/frame.cpp
)
include(${CMAKE_CURRENT_SOURCE_DIR}/image_sources.cmake OPTIONAL)
target_sources(cellfield_io PRIVATE ${CELLFIELD_IO_IMAGE_SOURCES})
add_library(cellfield::io ALIAS cellfield_io)
target_include_directories(cellfield_io PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_include_directories(cellfield_io SYSTEM PRIVATE ${HDF5_INCLUDE_DIRS})
target_link_libraries(cellfield_io
  PUBLIC cellfield_options nlohmann_json::nlohmann_json fmt::fmt
  PRIVATE ${HDF5_C_LIBRARIES} TIFF::TIFF PNG::PNG)
target_compile_definitions(cellfield_io PRIVATE ${HDF5_DEFINITIONS})
