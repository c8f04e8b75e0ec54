#pragma once
// HDF5 trajectories (layout documented in docs/file-format.md, version 1) and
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

inline constexpr int kTrajectoryFormatVersion = 1;
inline constexpr const char* kTrajectoryFormatName = "cellfield-trajectory";

struct TrajectoryLayout {
  Grid grid;
  int n_cells = 0;
  int patch_size = 0;                       // every cell's patch is patch_size^2 points
  std::string model;                        // activity model name
  std::vector<std::string> energy_terms;    // one scalar per frame each
  std::vector<std::string> solver_stats;    // /frames/solver/<name>: one scalar per frame each (optional)
  std::vector<std::string> cell_fields;     // extra per-cell patch fields (e.g. "Px", "Py")
  std::vector<std::string> cell_scalars;    // extra per-cell numbers (e.g. "S11", "S12")
  std::vector<unsigned char> allowed;       // optional domain mask (confinement), nx*ny
  int compression = 4;                      // deflate level for patches, 0 = none
};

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
  long n_frames = 0;                  // trajectory frames written up to this state
  std::string params_toml;            // resolved parameters of the run
  std::map<std::string, std::vector<double>> reals;
  std::map<std::string, std::vector<long long>> ints;
};

// Written to `path`.tmp then renamed, so a crash never leaves a half-written
// checkpoint under the final name.
void write_checkpoint(const std::string& path, const Checkpoint& cp);
Checkpoint read_checkpoint(const std::string& path);

}  // namespace cellfield::io
