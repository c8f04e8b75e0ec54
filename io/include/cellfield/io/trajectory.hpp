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
// The same for a w x h patch (w values per row).
double far_field_value(const float* v, int w, int h);

class TrajectoryWriter {
 public:
  // Creates `path` (replacing any file there).
  TrajectoryWriter(const std::string& path, const TrajectoryLayout& layout, const Params& params);
  ~TrajectoryWriter();
  TrajectoryWriter(const TrajectoryWriter&) = delete;
  TrajectoryWriter& operator=(const TrajectoryWriter&) = delete;

  // Appends one frame (every cell, every declared field and energy) and flushes.
  // The same as begin_frame(frame) + append_cells(frame.cells) + end_frame().
  void append(const Frame& frame);

  // A frame in pieces (docs/file-format.md), for a writer that never holds
  // every cell at once: the header (time, step, energy, solver; header.cells
  // is ignored), then the cells in label order (the i-th cell given is cell i)
  // in batches of any size, then end_frame(), which writes the time axis last
  // (the frame counts only then) and throws an internal Error unless exactly
  // layout.n_cells cells came. The file is the one append() writes. Memory
  // held by the writer: one batch of patches and a few numbers per cell.
  // A call that throws abandons the frame (not counted, earlier frames stay
  // readable); the next begin_frame() writes the same frame index again.
  void begin_frame(const Frame& header);
  void append_cells(const std::vector<CellRecord>& cells);
  void end_frame();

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

// A checkpoint written in pieces (cell ranges), for a writer that never holds
// every cell at once. The file is byte for byte the one write_checkpoint
// writes for the same arrays given whole (HDF5 stamps each dataset with the
// second it was created: only checkpoints written in the same second are
// identical bytes).
class CheckpointWriter {
 public:
  // Writes path + ".tmp"; commit() renames it onto path, as write_checkpoint
  // does. `header` holds step, time, n_frames, params_toml and the arrays
  // written whole (its reals / ints); per_cell_reals / per_cell_ints name the
  // arrays written in pieces and their values per cell (e.g. {"phi", L*L},
  // {"com", 2}, {"offset", 2}): each is n_cells * that many values, cell after
  // cell. A name may not be both whole and per cell.
  CheckpointWriter(const std::string& path, const Checkpoint& header, int n_cells,
                   const std::map<std::string, std::size_t>& per_cell_reals,
                   const std::map<std::string, std::size_t>& per_cell_ints);
  ~CheckpointWriter();  // without commit(): the .tmp is removed, an existing checkpoint at path untouched
  CheckpointWriter(const CheckpointWriter&) = delete;
  CheckpointWriter& operator=(const CheckpointWriter&) = delete;

  // Cells [first, first + count) of every per-cell array (each map holds every
  // per-cell key with count * (values per cell) values); calls must come in
  // order (first = cells so far). Internal Error otherwise.
  void append_cells(int first, int count, const std::map<std::string, std::vector<double>>& reals,
                    const std::map<std::string, std::vector<long long>>& ints);
  // Throws (internal Error) unless every cell came; then flushes, closes and
  // renames the file into place.
  void commit();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// A checkpoint read in pieces: the header, and hyperslabs of its arrays.
class CheckpointReader {
 public:
  explicit CheckpointReader(const std::string& path);  // same errors as read_checkpoint for a bad file
  ~CheckpointReader();
  CheckpointReader(const CheckpointReader&) = delete;
  CheckpointReader& operator=(const CheckpointReader&) = delete;

  const Checkpoint& header() const;  // step, time, n_frames, params_toml; reals / ints left empty
  // Values in /reals/key, else in /ints/key; 0 if absent from both.
  std::size_t size(const std::string& key) const;
  // Values [first, first + count) of /reals/key or /ints/key; InputError for a
  // missing key or a range beyond the array.
  std::vector<double> reals(const std::string& key, std::size_t first, std::size_t count) const;
  std::vector<long long> ints(const std::string& key, std::size_t first, std::size_t count) const;
  std::vector<std::string> real_keys() const;  // in name order
  std::vector<std::string> int_keys() const;

 private:
  friend Checkpoint read_checkpoint(const std::string& path);
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace cellfield::io
