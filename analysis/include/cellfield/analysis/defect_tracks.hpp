#pragma once
// Defect tracking frame to frame (docs/defects-and-flow.md, "Tracking"):
// each charge separately, linking as a linear assignment (Hungarian method)
// between the tracks seen in the last `memory` + 1 frames and the new
// detections, cost = squared minimum-image distance, links longer than
// `max_displacement` forbidden, and not linking costs max_displacement^2 on
// each side (so a link is taken whenever it is allowed and the total of squared
// displacements is smallest). Then creation events (a +1/2 and a -1/2 track
// starting in the same frame within `pair_distance`) and annihilations (both
// seen last in the same frame) are identified.
#include <vector>

#include "cellfield/analysis/defects.hpp"
#include "cellfield/io/grid.hpp"

namespace cellfield::analysis {

// Minimum-cost assignment of a rectangular cost matrix (rows x cols, row-major,
// rows <= cols): for every row the column assigned. O(rows^2 cols).
std::vector<int> linear_assignment(const std::vector<double>& cost, int rows, int cols);

struct TrackingOptions {
  double max_displacement = 1.0;  // length units, per link (whatever the frame gap)
  int memory = 3;                 // frames a defect may go undetected and keep its track
  double pair_distance = 2.0;     // length units, for creation / annihilation pairs
};

struct TrackedDefect {
  int frame = 0;  // index in the sequence given to track_defects
  double time = 0;
  Defect defect;
  int track = -1;
};

struct DefectTrack {
  int id = 0;
  double charge = 0;
  int first_frame = 0, last_frame = 0;
  int n_frames = 0;                 // detections
  std::vector<std::size_t> points;  // indices into DefectTracking::defects, in frame order
};

// One step of a track between consecutive detections.
struct DefectStep {
  int track = 0;
  double charge = 0;
  int frame = 0;  // frame of the later detection
  double time = 0;
  Vec2 velocity{0, 0};      // minimum-image displacement / time difference
  double motion_angle = 0;  // direction of velocity relative to the axis at the earlier
                            // detection: (-pi, pi] for +1/2, (-pi/3, pi/3] for -1/2, NaN else
};

struct DefectEvent {
  enum class Kind { creation, annihilation } kind;
  int frame = 0;
  double time = 0;
  Vec2 position{0, 0};  // midpoint (minimum image)
  int track_plus = -1, track_minus = -1;
  double distance = 0;
};

struct DefectTracking {
  std::vector<TrackedDefect> defects;  // every detection, frame order then (y, x)
  std::vector<DefectTrack> tracks;     // by id
  std::vector<DefectStep> steps;
  std::vector<DefectEvent> events;  // by frame, creations first
  int n_creations() const;
  int n_annihilations() const;
};

DefectTracking track_defects(const std::vector<std::vector<Defect>>& frames, const std::vector<double>& times,
                             const io::Grid& grid, const TrackingOptions& opts);

}  // namespace cellfield::analysis
