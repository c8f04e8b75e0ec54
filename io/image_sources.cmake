# Image side of cellfield::io: label images, skeletons, image frame sources and
# the generic CSV / JSON table writers. Included from io/CMakeLists.txt.
set(CELLFIELD_IO_IMAGE_SOURCES
  ${CMAKE_CURRENT_LIST_DIR}/src/table.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/label_image.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/image_readers.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/npy.cpp
  ${CMAKE_CURRENT_LIST_DIR}/src/image_source.cpp
)
