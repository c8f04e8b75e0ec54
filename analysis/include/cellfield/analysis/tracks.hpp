#pragma once
// Cells across frames: identities, velocities from centre-of-mass displacement,
// mean-square displacement.
#include <map>
#include <vector>

#include "cellfield/analysis/geometry.hpp"
#include "cellfield/io/frame.hpp"

namespace cellfield::analysis {

// For label movies whose labels are not kept from frame to frame: for each cell
// of `next`, the index of the cell of `prev` it continues, or -1. Pairs are
// taken greedily by decreasing overlap (pixels inside both), each cell at most
// once, and only when the overlap is at least `min_fraction` of the smaller of
// the two cells. Both frames must have the same grid.
std::vector<int> match_by_overlap(const io::Frame& prev, const io::Frame& next, double min_fraction = 0.5);

// Streaming tracker: feed frames in order; each call returns one track id per
// cell. Simulations keep their identities (track = label); label movies are
// matched by overlap. Positions are unwrapped across periodic boundaries by
// minimum-image steps, so tracks and MSD are continuous.
class CellTracker {
 public:
  struct Step {
    std::vector<int> track;       // per cell of the frame
    std::vector<Vec2> velocity;   // (r_t - r_{t-1}) / dt, NaN on a track's first frame
    std::vector<Vec2> unwrapped;  // continuous position
  };

  explicit CellTracker(bool keep_identities) : keep_identities_(keep_identities) {}
  Step add(const io::Frame& frame, const std::vector<CellShape>& shapes);

  // MSD(lag) = < |r(t + lag) - r(t)|^2 > over all tracks and start frames.
  struct MsdRow {
    int lag = 0;
    double time = 0;  // lag in time units (mean over the pairs)
    double msd = 0;
    long n = 0;  // pairs averaged
  };
  std::vector<MsdRow> msd() const;

 private:
  struct Point {
    int frame;
    double time;
    Vec2 r;
  };
  bool keep_identities_;
  int frames_ = 0;
  int next_track_ = 0;
  double prev_time_ = 0;
  io::Frame prev_frame_;
  std::vector<int> prev_track_;
  std::map<int, std::vector<Point>> tracks_;  // track -> points in frame order
};

}  // namespace cellfield::analysis
