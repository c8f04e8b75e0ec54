#pragma once
// HDF5 trajectories (layout documented in docs/file-format.md, versions 1-2) and
// checkpoints. Trajectory frames are flushed as they are written, in SWMR mode,
// so that a run killed at any moment leaves a readable file holding every
// completed frame.
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "cellfield/io/frame.hpp"
#include "cellfield/io/frame_source.hpp"
#include "cellfield/io/params.hpp"

namespace cellfield::io {

// Newest trajectory format this build reads. Files with full level sets are
// written as version 1 (which older readers also read), compact ones as 2.
inline constexpr int kTrajectoryFormatVersion = 2;
inline constexpr int kCheckpointFormatVersion = 1;
inline constexpr const char* kTrajectoryFormatName = "cellfield-trajectory";

// How the per-cell patches (phi and the model's fields) are stored
// (docs/file-format.md): every patch point in float32 (full), or only the
// bounding box of the points where phi differs from the cell's far-field value
// by more than level_set_tolerance, quantised to int16 (compact).
enum class LevelSetStorage { full, compact };
// Smallest quantum of the compact form: values are multiples of 2^-14 (patches
// with |value| >= 2 get a larger power of two).
inline constexpr float kLevelSetQuantum = 1.0f / 16384.0f;

struct TrajectoryLayout {
  Grid grid;
  int n_cells = 0;
  int patch_size = 0;                     // every cell's patch is patch_size^2 points
  std::string model;                      // activity model name
  std::vector<std::string> energy_terms;  // one scalar per frame each
  std::vector<std::string> solver_stats;  // /frames/solver/<name>: one scalar per frame each (optional)
  std::vector<std::string> cell_fields;   // extra per-cell patch fields (e.g. "Px", "Py")
  std::vector<std::string> cell_scalars;  // extra per-cell numbers (e.g. "S11", "S12")
  std::vector<unsigned char> allowed;     // optional domain mask (confinement), nx*ny
  int compression = 4;                    // deflate level for patches, 0 = none
  LevelSetStorage level_sets = LevelSetStorage::full;
  double level_set_tolerance = 0.01;  // compact: |phi - far field| beyond this is stored
};

// A cell record with its patch (phi and fields) re-embedded in a patch of side
// L_new centred on the old one (L_new - L_old even): new points take the
// far-field value of each array (far_field_value), the offset moves by
// (L_old - L_new) / 2. A smaller L_new crops the centre.
CellRecord reembed_cell(const CellRecord& c, int L_new);
// Far-field value of a square patch of side L: the median of its outermost
// ring of points (robust to a cell touching part of the edge).
double far_field_value(const double* v, int L);
double far_field_value(const float* v, int L);

class TrajectoryWriter {
 public:
  // Creates `path` (replacing any file there).
  TrajectoryWriter(const std::string& path, const TrajectoryLayout& layout, const Params& params);
  ~TrajectoryWriter();
  TrajectoryWriter(const TrajectoryWriter&) = delete;
  TrajectoryWriter& operator=(const TrajectoryWriter&) = delete;

  // Appends one frame (every cell, every declared field and energy) and flushes.
  void append(const Frame& frame);
  int n_frames() const;
  void close();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

class TrajectoryReader final : public FrameSource {
 public:
  explicit TrajectoryReader(const std::string& path);
  ~TrajectoryReader() override;

  int n_frames() const override;
  Frame read(int k) const override;
  bool is_simulation() const override { return true; }
  std::string description() const override;

  const TrajectoryLayout& layout() const;
  const std::string& params_toml() const;
  int format_version() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// A checkpoint: the complete state needed to continue a run bit for bit.
struct Checkpoint {
  long step = 0;
  double time = 0.0;
  long n_frames = 0;        // trajectory frames written up to this state
  std::string params_toml;  // resolved parameters of the run
  std::map<std::string, std::vector<double>> reals;
  std::map<std::string, std::vector<long long>> ints;
};

// Written to `path`.tmp then renamed, so a crash never leaves a half-written
// checkpoint under the final name.
void write_checkpoint(const std::string& path, const Checkpoint& cp);
Checkpoint read_checkpoint(const std::string& path);

}  // namespace cellfield::io
