// The parts of Simulation that talk to other processes: moving cells to the
// owner of their block, agreeing on failures, reducing maxima
// (docs/parallel.md).
#include "cellfield/solver/simulation.hpp"

#include <fmt/format.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "cellfield/io/error.hpp"
#include "cell_bytes.hpp"
#include "halo.hpp"
#include "../phase_timer.hpp"

namespace cellfield::solver {

void Simulation::migrate() {
  if (comm_->size() == 1) return;
  const int me = comm_->rank();
  const auto adj = decomp_.adjacent(me);
  std::vector<Message> out(adj.size()), in(adj.size());
  for (std::size_t k = 0; k < adj.size(); ++k) {
    out[k].peer = in[k].peer = adj[k];
    out[k].tag = in[k].tag = 200;
  }
  std::vector<CellState> keep;
  keep.reserve(cells_.size());
  bool changed = false;
  for (auto& c : cells_) {
    const int owner = decomp_.owner(c.com[0], c.com[1]);
    if (owner == me) {
      keep.push_back(std::move(c));
      continue;
    }
    const auto it = std::find(adj.begin(), adj.end(), owner);
    if (it == adj.end())
      throw Error(fmt::format("internal: cell {} moved from process {} to {}, not a neighbour", c.id, me, owner),
                  ExitCode::internal);
    append_cell_bytes(c, out[std::size_t(it - adj.begin())].bytes);
    changed = true;
  }
  comm_->exchange(out, in);
  for (const auto& m : in) {
    std::size_t pos = 0;
    while (pos < m.bytes.size()) {
      keep.push_back(read_cell_bytes(m.bytes, pos));
      changed = true;
    }
  }
  std::sort(keep.begin(), keep.end(), [](const CellState& a, const CellState& b) { return a.id < b.id; });
  cells_ = std::move(keep);
  if (changed) init_work();
  sums_current_ = false;
}

std::string Simulation::agree_failure(const std::vector<std::string>& local) const {
  long long best = std::numeric_limits<long long>::max();
  std::string msg;
  for (std::size_t i = 0; i < local.size(); ++i)
    if (!local[i].empty() && cells_[i].id < best) best = cells_[i].id, msg = local[i];
  if (comm_->size() == 1) return msg;
  const long long none = std::numeric_limits<long long>::max();
  long long key = best == none ? none : best * comm_->size() + comm_->rank();
  comm_->min(&key, 1);
  if (key == none) return "";
  comm_->broadcast(msg, int(key % comm_->size()));
  mark_agreed();  // every process throws it
  return msg;
}

double Simulation::global_max(double v) {
  PhaseTimer t(phase_["reductions"]);
  comm_->max(&v, 1);
  return v;
}

std::function<void(SumFields&)> Simulation::timed_halo_exchange() {
  auto exchange = make_halo_exchange(comm_, decomp_);
  return [this, exchange](SumFields& s) {
    PhaseTimer t(phase_["halo exchange"]);
    exchange(s);
  };
}

}  // namespace cellfield::solver
