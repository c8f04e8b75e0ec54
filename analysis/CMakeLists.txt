# cellfield::analysis — reads Frames through cellfield::io; never includes a
# solver header.
add_library(cellfield_analysis
  src/geometry.cpp
  src/topology.cpp
  src/interaction.cpp
  src/statistics.cpp
  src/bond_order.cpp
  src/tracks.cpp
  src/cell_analysis.cpp
)
add_library(cellfield::analysis ALIAS cellfield_analysis)
target_include_directories(cellfield_analysis PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(cellfield_analysis
  PUBLIC cellfield::io
  PRIVATE CGAL::CGAL GSL::gsl Eigen3::Eigen OpenMP::OpenMP_CXX)
# Analysis II: nematic field, defects and their tracking, flow, strain, kymographs.
target_sources(cellfield_analysis PRIVATE
  src/fft_util.cpp
  src/nematic_field.cpp
  src/defects.cpp
  src/defect_tracks.cpp
  src/velocity_field.cpp
  src/correlation.cpp
  src/strain.cpp
  src/kymograph.cpp
  src/defect_flow.cpp
  src/image_orientation.cpp
)
target_link_libraries(cellfield_analysis PRIVATE PkgConfig::FFTW3 fmt::fmt)
