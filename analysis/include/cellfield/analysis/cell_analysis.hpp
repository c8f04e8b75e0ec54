#pragma once
// The cell analysis of `cellfield analyze cells`: geometry, neighbours,
// vertices, coordination statistics, k-Gamma, psi6, tracks and MSD for every
// frame of a FrameSource, returned as tables with stable column names (see
// docs/analysis.md for every column and key).
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "cellfield/analysis/geometry.hpp"
#include "cellfield/analysis/statistics.hpp"
#include "cellfield/analysis/topology.hpp"
#include "cellfield/io/frame_source.hpp"
#include "cellfield/io/table.hpp"

namespace cellfield::analysis {

// A figure frame meaning "the last frame of the input" (what a simulation is
// looked at for; its frame 0 is the initial condition).
inline constexpr int kLastFrame = -2;

// Which frames get rim cells (cells facing unlabelled background, see
// topology.hpp) flagged on_border: automatic = label images and frames with a
// wall mask (confinements), not unconfined simulations, whose gaps between
// cells at rest can exceed the default max_gap everywhere.
enum class RimCells { automatic, on, off };
RimCells parse_rim_cells(const std::string& name);  // "auto" | "on" | "off"

struct CellAnalysisOptions {
  TopologyOptions topology;  // relation, min_interaction, max_gap, merge_length, min_contact, min_exposed
  RimCells rim = RimCells::automatic;
  bool include_border = false;  // count border / wall / rim cells in the statistics
  KGammaVariable kgamma = KGammaVariable::ar;
  // Frame whose contours go to the contours table (the cell map figure):
  // kLastFrame (default) = the last one, -1 = none.
  int contour_frame = kLastFrame;
  // Further frames whose contours go to the contours table (snapshot figures).
  std::vector<int> snapshot_frames;
  // Merge lengths, as fractions of each frame's mean cell radius sqrt(<A>/pi),
  // at which the vertices are clustered as well: the summary's
  // rosette_ratio_by_merge_length (docs/analysis.md). Empty: none.
  std::vector<double> rosette_radius_fractions = {0.05, 0.1, 0.2, 0.4};
};

// One frame, analysed on its own.
struct FrameAnalysis {
  std::vector<CellShape> shapes;  // frame order
  Topology topology;
  std::vector<double> psi6;            // |psi6| per cell
  std::vector<char> vertex_on_border;  // per vertex: within reach of the image border
  // Per rosette_radius_fractions: the frame's mean cell radius times it, and
  // per vertex of topology.extra_vertices, whether it is within reach of the image border.
  std::vector<double> extra_merge_lengths;
  std::vector<std::vector<char>> extra_vertex_on_border;
  std::vector<char> rim;               // per cell: faces unlabelled background (also on_border)
  // Per cell: the 4-connected pieces of its region (phi > 0), 1 for a whole cell
  // (docs/analysis.md, "A cell in pieces").
  std::vector<int> pieces;
};

// Border margin (length) used for the on_border flag: one pixel plus max_gap,
// so that a cell separated from the image edge by an admissible gap is flagged.
double border_margin(const io::Grid& grid, const TopologyOptions& resolved);

FrameAnalysis analyze_frame(const io::Frame& frame, const CellAnalysisOptions& opts);

// Fractions of the grid's points inside (phi > 0) at least one cell and inside
// two or more cells. Label images give overlap 0 by construction; phase fields
// can overlap (docs/analysis.md, "Overlap"). Points of a bounded grid outside
// it are not counted; with a confinement (frame.allowed set) only the points
// inside the wall count, in the numerator and the denominator.
struct Coverage {
  double covered = 0;
  double overlap = 0;
};
Coverage frame_coverage(const io::Frame& frame);

struct CellAnalysisResult {
  io::Table cells;     // frame,time,label,track,x,y,area,perimeter,aspect_ratio,orientation,
                       // S11,S12,q,on_border,psi6,vx,vy,kgamma_x,rim
  io::Table vertices;  // frame,x,y,degree,on_border
  io::Table msd;       // lag,time,msd,n
  io::Table tracks;    // track,label,first_frame,last_frame,n_frames,mean_psi6,mean_speed,on_border
  io::Table contours;  // frame,label,loop,x,y (the figure frame and the snapshot frames)
  io::Table frames;    // frame,time,n_cells,n_cells_used,mean_q,mu,mean_aspect_ratio,mean_speed,
                       // n_vertices,n_rosettes,cells_in_pieces,covered_fraction,overlap_fraction
  nlohmann::json summary;
};

inline constexpr const char* kCellAnalysisSchema = "cellfield.analyze.cells/1";

CellAnalysisResult analyze_cells(const io::FrameSource& source, const CellAnalysisOptions& opts);

}  // namespace cellfield::analysis
