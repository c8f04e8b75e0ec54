#pragma once
// Output of a run spread over processes (docs/parallel.md, "Output"): process
// 0 writes the one trajectory and the one checkpoint; the cells come to it in
// chunks of consecutive ids, so that it never holds every cell at once.
#include <functional>
#include <map>
#include <string>

#include "cellfield/io/trajectory.hpp"
#include "cellfield/solver/simulation.hpp"

namespace cellfield::solver {

// Cells per chunk gathered on process 0.
inline constexpr int kOutputChunk = 256;

// Runs `fn` on process `root` and makes its outcome everybody's: an
// cellfield::Error there is thrown (marked agreed) on every process.
void on_root(const Comm& comm, const std::function<void()>& fn, int root = 0);

// Runs `fn` on every process; an cellfield::Error on any of them is thrown
// (marked agreed) on all, the lowest such process's message.
void on_all(const Comm& comm, const std::function<void()>& fn);

// The current frame (with the solver's statistics) appended through `writer`,
// which only process 0 holds (nullptr elsewhere); patches smaller than
// `file_patch` (the trajectory's patch size, kept when the patches shrink) are
// re-embedded in it, padded with each array's far-field value. Collective.
void write_frame(Simulation& sim, io::TrajectoryWriter* writer, const std::map<std::string, double>& solver_stats,
                 int file_patch);
// The checkpoint written to `path` by process 0. Collective.
void write_checkpoint(const Simulation& sim, const std::string& path, long n_frames);

}  // namespace cellfield::solver
