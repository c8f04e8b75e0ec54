#pragma once
// Neighbour graph, vertices and rosettes from a Delaunay triangulation of the
// cells' boundary samples (see docs/analysis.md, "Neighbours and vertices").
//
// Two cells are neighbours when they share a membrane: the Voronoi edges dual
// to the Delaunay edges that bridge the two cells' samples across at most
// max_gap add up to at least min_contact. A corner contact of one pixel has a
// membrane of (nearly) zero length and is not a neighbour. A vertex is a
// cluster (single linkage within merge_length) of Delaunay triangles whose
// three samples belong to three different cells and at least two of whose
// sides bridge a gap; its degree is the number of distinct cells in the cluster.
// A cell whose boundary has a stretch of at least min_exposed bridged to no
// other cell faces unlabelled background (the rim of the tissue, a hole).
#include <vector>

#include "cellfield/analysis/geometry.hpp"
#include "cellfield/io/frame.hpp"

namespace cellfield::analysis {

struct TopologyOptions {
  // All lengths in physical units; NaN = the default in terms of the grid spacing h.
  double max_gap = io::kNaN;       // default 2 h
  double merge_length = io::kNaN;  // default max(1.5 h, (max_gap + h) / 2)
  double min_contact = io::kNaN;   // default 1.5 h
  // A stretch of a cell's boundary at least this long with no other cell
  // within max_gap makes the cell touch the background (a rim cell).
  double min_exposed = io::kNaN;   // default max_gap + 2 h

  TopologyOptions resolved(double h) const;  // defaults filled in
};

struct Contact {
  int a = 0, b = 0;   // cell indices in frame order, a < b
  double length = 0;  // membrane length (Voronoi measure), length units
};

struct Vertex {
  Vec2 position{0, 0};     // wrapped into the box when periodic
  std::vector<int> cells;  // cell indices in frame order, sorted
  int degree() const { return int(cells.size()); }
};

struct Topology {
  std::vector<std::vector<int>> neighbours;  // per cell, sorted cell indices
  std::vector<Contact> contacts;             // every bridged pair, also those below min_contact
  std::vector<Vertex> vertices;              // sorted by (y, x)
  // Per cell: the longest stretch of its boundary (length units, along its
  // contour) whose samples bridge to no other cell: it faces the background.
  std::vector<double> exposed_length;
  TopologyOptions options;                   // as resolved
};

Topology frame_topology(const io::Frame& frame, const std::vector<CellShape>& shapes,
                        const TopologyOptions& opts = {});

}  // namespace cellfield::analysis
