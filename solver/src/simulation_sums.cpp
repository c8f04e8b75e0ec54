// The sum fields' orchestration: each cell's contributions, their assembly on
// this process's window (completed by the halo exchange under MPI) and each
// cell's "sum minus own"; the model's own sum channels (docs/numerics.md).
#include "cellfield/solver/simulation.hpp"

#include <fmt/format.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "cellfield/io/error.hpp"
#include "kernels.hpp"
#include "parallel/halo.hpp"
#include "phase_timer.hpp"

namespace cellfield::solver {

void Simulation::own_contributions(int i) {
  auto& w = work_[i];
  const Field& p = cells_[i].patch.phi;
  const bool second =
      cfg_.scheme == Scheme::Linearized || (multigrid_ && multigrid_stale_);  // w'' for the multigrid setup
  if (second && w.d2w.size() != p.size()) w.d2w.resize(p.size());
  kernels::interaction_functions(p.data(), int(p.size()), 3.0 / (cfg_.eps * std::sqrt(2.0)), w.w.data(), w.dw.data(),
                                 w.B.data(), w.dB.data(), second ? w.d2w.data() : nullptr);
}

void Simulation::gather_others(int i) {
  auto& w = work_[i];
  const auto& pl = cells_[i].patch.placement();
  sums_.gather_minus(0, pl, w.w.data(), w.others_w.data());
  sums_.gather_minus(1, pl, w.B.data(), w.others_B.data());
}

void Simulation::ensure_sums() {
  if (sums_current_) return;
  const int n = n_local();
  {
    PhaseTimer t(phase_["own w, B"]);
#pragma omp parallel for schedule(dynamic, 1)
    for (int i = 0; i < n; ++i)
      if (!(freezing_ || sweep_colour_ >= 0) || work_[i].own_stale) {
        own_contributions(i);
        work_[i].own_stale = false;
      }
  }
  std::vector<io::PatchPlacement> pl(n);
  std::vector<std::vector<const double*>> contrib(2, std::vector<const double*>(n));
  for (int i = 0; i < n; ++i) {
    pl[i] = cells_[i].patch.placement();
    contrib[0][i] = work_[i].w.data();
    contrib[1][i] = work_[i].B.data();
  }
  {
    PhaseTimer t(phase_["assemble sums (incl. halo exchange)"]);
    sums_.assemble(pl, contrib);
  }
  PhaseTimer t(phase_["gather others"]);
  // (A cell held fixed by numerics.freeze_tol is not mapped: its own
  // contributions are those of its unchanged phi, and it reads no sums.)
#pragma omp parallel for schedule(dynamic, 1)
  for (int i = 0; i < n; ++i)
    if ((!freezing_ || work_[i].sweep != CellWork::Sweep::Frozen) && (sweep_colour_ < 0 || colour_[i] == sweep_colour_))
      gather_others(i);
  sums_current_ = true;
}

void Simulation::assemble_model_sums() {
  const int n = n_local(), nch = model_->n_sum_channels();
#pragma omp parallel for schedule(dynamic, 1)
  for (int i = 0; i < n; ++i) {
    const CellView v{cells_[i], work_[i], cfg_.grid};
    model_->sum_contributions(cells_[i].id, v, work_[i].model_own);
  }
  std::vector<io::PatchPlacement> pl(n);
  std::vector<std::vector<const double*>> contrib(nch, std::vector<const double*>(n));
  for (int i = 0; i < n; ++i) {
    pl[i] = cells_[i].patch.placement();
    for (int c = 0; c < nch; ++c) contrib[c][i] = work_[i].model_own[c].data();
  }
  model_sums_.assemble(pl, contrib);
#pragma omp parallel for schedule(dynamic, 1)
  for (int i = 0; i < n; ++i)
    for (int c = 0; c < nch; ++c) model_sums_.gather(c, cells_[i].patch.placement(), work_[i].model_sum[c].data());
}

}  // namespace cellfield::solver
