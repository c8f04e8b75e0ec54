#pragma once
// Neighbour graph, vertices and rosettes from a Delaunay triangulation of the
// cells' boundary samples (see docs/analysis.md, "Neighbours and vertices").
//
// Two relations (NeighbourRelation below): by the model's interaction integral
// (simulations, the default there), or by a shared membrane (images):
// two cells are neighbours when they share a membrane: the Voronoi edges dual
// to the Delaunay edges that bridge the two cells' samples across at most
// max_gap add up to at least min_contact. A corner contact of one pixel has a
// membrane of (nearly) zero length and is not a neighbour. A vertex is a
// cluster (single linkage within merge_length) of Delaunay triangles whose
// three samples belong to three different cells and at least two of whose
// sides bridge a gap; its degree is the number of distinct cells in the cluster.
// A cell whose boundary has a stretch of at least min_exposed bridged to no
// other cell faces unlabelled background (the rim of the tissue, a hole).
#include <cstdint>
#include <string>
#include <vector>

#include "cellfield/analysis/geometry.hpp"
#include "cellfield/io/frame.hpp"

namespace cellfield::analysis {

// Which relation makes two cells neighbours (docs/analysis.md):
//  - interaction: the model's. Their interaction integral (1/2) int B(phi_i) w(phi_j)
//    + B(phi_j) w(phi_i), divided by that of a flat touching contact per unit
//    length (the pair's interaction length), is at least min_interaction times
//    the side of a regular hexagon of the pair's mean area. Boundary samples
//    bridge (membranes, vertices, rim cells) only between such neighbours and
//    within the gap at which a flat contact's interaction falls to
//    min_interaction of a touching one's. Needs the run's physics.eps.
//  - membrane: a shared membrane (Voronoi measure of bridging Delaunay edges,
//    within max_gap) of at least min_contact. For label images.
//  - tiling: the tiling the phase fields define (simulations, the default
//    there). Each grid point belongs to the cell whose phi is largest there,
//    provided that phi is at least that of a flat interface profile at
//    `reach` outside its zero level set (default: the interaction range of
//    min_interaction, 3.31 eps at 0.01); the membrane relation (at its
//    label-image defaults) is then applied to that label map. Cells whose
//    interfaces face each other across a gap up to twice the reach share a
//    membrane, and three-cell junctions are vertices, as in the confluent
//    tilings the model is compared with. Needs the run's physics.eps.
//  - automatic: tiling for frames carrying physics.eps (simulations) unless
//    max_gap or min_contact is given; membrane otherwise.
enum class NeighbourRelation { automatic, interaction, membrane, tiling };
// "auto" | "interaction" | "membrane" | "tiling"
NeighbourRelation parse_neighbour_relation(const std::string& name);
const char* to_string(NeighbourRelation r);

// The tiling relation's label map: per grid point (row-major nx * ny) the index
// in frame order of the cell whose phi is largest there, if that phi is at
// least phi_min; -1 elsewhere (the first cell wins a tie).
std::vector<int> tiling_labels(const io::Frame& frame, double phi_min);
// Fills the junction voids of a tiling label map in place: every connected
// region of background points (4-neighbours, wrapping on periodic grids) of
// at most max_points points that touches neither a forbidden point
// (frame.allowed) nor the edge of a bounded grid goes to the cells around it,
// each point to the cell whose region is nearest (breadth-first from the
// void's rim, the first cell in frame order on a tie; a point the nearest
// cell's patch does not hold goes to the next front that reaches it).
// Returns the number of voids filled.
int fill_tiling_voids(std::vector<int>& label, const io::Frame& frame, std::int64_t max_points);
// The label map (with its voids of up to max_void_area filled; 0: none) as a
// frame of +1/-1 indicator patches (each on its cell's own patch), for the
// membrane relation.
io::Frame tiling_frame(const io::Frame& frame, double phi_min, double max_void_area = 0);

// Default of TopologyOptions::min_interaction.
inline constexpr double kDefaultMinInteraction = 0.01;
// Default of TopologyOptions::max_void, as a fraction of the mean cell area.
inline constexpr double kDefaultMaxVoid = 0.25;

struct TopologyOptions {
  NeighbourRelation relation = NeighbourRelation::automatic;
  // Interaction relation: the fraction of a flat contact's interaction (see above).
  double min_interaction = io::kNaN;  // default kDefaultMinInteraction
  double eps = io::kNaN;              // interface width of the run (set from the frame)
  // Tiling relation: how far outside its zero level set a cell's region of the
  // tiling reaches, length units (default interaction_range(min_interaction) eps).
  double reach = io::kNaN;
  // Tiling relation: background regions of the label map up to this area
  // (length^2) that cells enclose are junction voids and are shared out to
  // them (fill_tiling_voids). Default kDefaultMaxVoid times the frame's mean
  // cell area (inside phi > 0); 0 keeps every void.
  double max_void = io::kNaN;
  // All lengths in physical units; NaN = the default in terms of the grid spacing h.
  double max_gap = io::kNaN;       // default 2 h (interaction: the interaction range)
  double merge_length = io::kNaN;  // default max(1.5 h, (max_gap + h) / 2)
  double min_contact = io::kNaN;   // default 1.5 h
  // A stretch of a cell's boundary at least this long with no other cell
  // within max_gap makes the cell touch the background (a rim cell).
  double min_exposed = io::kNaN;  // default max_gap + 2 h

  TopologyOptions resolved(double h) const;  // defaults filled in (membrane relation)
  // The relation chosen for this frame and every default filled in. Throws
  // InputError when the interaction relation is asked for a frame without
  // physics.eps.
  TopologyOptions resolved(const io::Frame& frame) const;
};

struct Contact {
  int a = 0, b = 0;   // cell indices in frame order, a < b
  double length = 0;  // membrane length (Voronoi measure), length units
  // Interaction relation: the pair's interaction integral over that of a flat
  // touching contact per unit length (length units); NaN for the membrane relation.
  double interaction = io::kNaN;
};

struct Vertex {
  Vec2 position{0, 0};     // wrapped into the box when periodic
  std::vector<int> cells;  // cell indices in frame order, sorted
  int degree() const { return int(cells.size()); }
};

struct Topology {
  std::vector<std::vector<int>> neighbours;  // per cell, sorted cell indices
  // Every bridged pair, also those below min_contact; for the interaction
  // relation also every pair whose interaction length is at least 1 % of its threshold.
  std::vector<Contact> contacts;
  std::vector<Vertex> vertices;  // sorted by (y, x)
  // Per extra merge length of frame_topology: the vertices at that merge length.
  std::vector<std::vector<Vertex>> extra_vertices;
  // Per cell: the longest stretch of its boundary (length units, along its
  // contour) whose samples bridge to no other cell: it faces the background.
  std::vector<double> exposed_length;
  TopologyOptions options;  // as resolved
};

// extra_merge_lengths (length units): further merge lengths whose vertices are
// found as well (Topology::extra_vertices), from the same junction candidates:
// the rosette ratio against the merge length in one pass (docs/analysis.md,
// "The rosette ratio against the merge length").
Topology frame_topology(const io::Frame& frame, const std::vector<CellShape>& shapes, const TopologyOptions& opts = {},
                        const std::vector<double>& extra_merge_lengths = {});

}  // namespace cellfield::analysis
