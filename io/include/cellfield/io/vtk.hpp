#pragma once
// VTK XML output for ParaView (docs/vtk.md): image data (.vti) on a Grid, poly
// data (.vtp) of points, polygons and vertices, and the .pvd collection that
// makes a time series of them. Plain containers in, files out: this header knows
// nothing of cells or defects (apps/cmd_export_vtk.cpp composes them) and does
// not expose VTK types, so only cellfield::vtk links VTK.
//
// Arrays (and points) are written as float32 by default, float64 on request
// (NaN kept: ParaView shows it as the NaN colour), as raw appended data in
// zlib-compressed blocks. Files go to a temporary name and are renamed, like
// every cellfield output.
#include <array>
#include <string>
#include <vector>

#include "cellfield/io/grid.hpp"

namespace cellfield::io::vtk {

// A named array of `components` values per tuple, tuple-major.
struct Array {
  std::string name;
  int components = 1;
  std::vector<double> values;

  std::size_t n_tuples() const { return components > 0 ? values.size() / components : 0; }
};

// Point data on the grid's nx x ny points (row-major, iy slow), origin (0, 0),
// spacing h: point (ix, iy) at (ix h, iy h, 0) as in the trajectory.
struct ImageData {
  Grid grid;
  std::vector<Array> point_data;
};

// Points in the z = 0 plane; cells are polygons (closed loops of point
// indices, not repeating the first) or single-point vertices. Cell data has one
// tuple per cell in VTK's order: the vertices first, then the polygons.
struct PolyData {
  std::vector<std::array<double, 2>> points;
  std::vector<std::vector<long>> polygons;
  std::vector<long> vertices;
  std::vector<Array> point_data;
  std::vector<Array> cell_data;
};

enum class Precision { float32, float64 };

// Throws cellfield::Error naming the file when an array's length does not
// match its tuples (exit code 1) or the write fails (exit code 4, with the
// system's reason).
void write_image_data(const ImageData& image, const std::string& path, Precision precision = Precision::float32);
void write_poly_data(const PolyData& poly, const std::string& path, Precision precision = Precision::float32);

// One entry of a .pvd collection: `file` relative to the .pvd's folder.
struct CollectionEntry {
  double time = 0;
  int part = 0;
  std::string name;  // shown as the block name in ParaView (may be empty)
  std::string file;
};
void write_collection(const std::vector<CollectionEntry>& entries, const std::string& path);

}  // namespace cellfield::io::vtk
