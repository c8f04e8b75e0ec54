#pragma once
// The memory a run needs, estimated from its parameters before anything is
// allocated (docs/errors.md, "Memory"): `cellfield run` prints it and refuses a
// run that needs more than the machine has available (or --max-memory).
#include <cstdint>
#include <string>

#include "cellfield/io/params.hpp"
#include "cellfield/solver/config.hpp"

namespace cellfield::solver {

// Arrays of patch_size^2 doubles that the time step keeps for every cell: phi
// and the work arrays w, w', B, B', sum_{j != i} w, sum_{j != i} B
// (cell_state.hpp). Model fields, model sum channels, varying velocities and
// the linearized scheme's w'' come on top (memory_estimate.cpp).
// The implicit scheme's history and iteration arrays come on top
// (implicit_arrays in memory_estimate.cpp: 19 for the random model at
// Anderson depth 5).
inline constexpr int kPerCellArrays = 7;

struct MemoryEstimate {
  double per_cell_bytes = 0;   // persistent state and work arrays of one cell
  double grid_bytes = 0;       // global sum fields and wall fields
  double transient_bytes = 0;  // largest temporary: a checkpoint or frame being written
  double fixed_bytes = 0;      // per-thread buffers and the program itself
  double cells = 0;            // cells counted (one process's bound on several)
  double total() const;
  // "about 1.2 GiB (10000 cells x 160^2 points: 1.1 GiB; grid 667 x 667: 10
  // MiB; ...)"
  std::string describe(int n_cells, int patch) const;
};

// `n_threads` is the OpenMP thread count of the run; with n_processes > 1 the
// estimate is one process's (docs/parallel.md).
MemoryEstimate estimate_memory(const io::Params& params, const SimConfig& cfg, int n_threads, int n_processes = 1);

// Memory available to this process, bytes: MemAvailable of /proc/meminfo,
// lowered to the cgroup's limit minus its use when there is one; 0 = unknown.
double available_memory_bytes();

// "1.5 GiB", "320 MiB": binary units, two significant digits at least.
std::string format_bytes(double bytes);

// Parses "8G", "512M", "2.5GiB", "1e9" (bytes); throws cellfield::Error
// naming the option on anything else.
double parse_memory_size(const std::string& text, const std::string& option);

// Refuses (exit code 2) a run whose estimate exceeds `limit_bytes` (> 0) or,
// when it is 0, the available memory; returns the estimate.
MemoryEstimate check_memory(const io::Params& params, const SimConfig& cfg, int n_threads, double limit_bytes,
                            int n_processes = 1);

// Smallest start radius accepted, in units of physics.eps (docs/errors.md):
// smaller cells vanish in the first relaxation steps. Measured at the default
// physics (Ca, In, init.gap) with lattice starts: radius 6.5 eps (packing 0.3),
// 7.1 and 7.8 eps (packing 0.9) vanished, 8.1 and 8.5 eps survived. The bound
// leaves a margin for other physics, so a start radius between it and about
// 8 eps may still stop at step 0 with "cell vanished".
inline constexpr double kMinStartRadiusInEps = 7.0;

// Refuses (exit code 2), before any allocation, a cell count whose discs at
// init.packing are too small to survive (lattice and random starts).
void check_cells_fit(const io::Params& params, const SimConfig& cfg);

}  // namespace cellfield::solver
