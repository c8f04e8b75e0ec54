#include "cellfield/solver/simulation.hpp"

#include <fmt/format.h>
#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include "cellfield/io/error.hpp"
#include "cellfield/io/trajectory.hpp"
#include "cellfield/solver/initial_conditions.hpp"
#include "multigrid.hpp"
#include "central4.hpp"
#include "images.hpp"
#include "phase_timer.hpp"
#include "kernels.hpp"
#include "spectral_solver.hpp"
#include "terms/area.hpp"
#include "linearized_step.hpp"
#include "parallel/cell_bytes.hpp"
#include "parallel/halo.hpp"

namespace cellfield::solver {

Simulation::Simulation(const io::Params& params, std::shared_ptr<const Comm> comm, std::array<int, 2> blocks)
    : params_(params), cfg_(SimConfig::from(params)), comm_(std::move(comm)) {
  if (comm_->size() > 1) decomp_ = Decomposition(cfg_.grid, cfg_.patch, comm_->size(), blocks);
  // Every process places every disc (cheap) and builds the cells of its block.
  const auto discs = initial_discs(cfg_);
  const int me = comm_->rank();
  cells_ = make_initial_cells(discs, cfg_, [&](int i) { return decomp_.owner(discs[i].x, discs[i].y) == me; });
  init_common();
}

Simulation::Simulation(const io::Params& params, std::vector<CellState> cells)
    : params_(params), cfg_(SimConfig::from(params)), comm_(serial_comm()), cells_(std::move(cells)) {
  cfg_.n_cells = int(cells_.size());
  for (int i = 0; i < int(cells_.size()); ++i)
    if (cells_[i].id < 0) cells_[i].id = i;
  init_common();
}

Simulation::~Simulation() = default;
Simulation::Simulation(Simulation&&) noexcept = default;

void Simulation::init_common() {
  terms_ = make_terms(params_, cfg_);
  model_ = make_model(params_, cfg_);
  double kappa = 0.0, linear = 0.0;
  for (const auto& t : terms_) {
    kappa += t->implicit_kappa();
    linear += t->implicit_linear();
  }
  n_threads_ = std::max(1, omp_get_max_threads());
  const int L = cfg_.patch;
  solver_ = std::make_unique<PatchSolver>(L, cfg_.grid.h, cfg_.tau, cfg_.stab, linear, kappa, n_threads_);
  kappa_ = kappa;
  linear_ = linear;
  if (cfg_.scheme == Scheme::Linearized)
    precond_ = PatchSolver::linear_operator(L, cfg_.grid.h, cfg_.tau * linear, cfg_.tau * kappa, n_threads_);
  if (comm_->size() == 1) decomp_ = Decomposition(cfg_.grid, cfg_.patch, 1);
  const Window win = decomp_.window(comm_->rank());
  sums_ = SumFields(cfg_.grid, 2, win);
  if (comm_->size() > 1) sums_.complete = timed_halo_exchange();
  scratch_.resize(n_threads_);
  for (auto& s : scratch_)
    for (Field* f : {&s.mu, &s.g, &s.lap, &s.rhs, &s.tmp, &s.adv}) f->setZero(L * L);
  const auto names = model_->field_names();
  ModelContext ctx{cfg_.grid, cfg_.tau, step_, std::uint64_t(cfg_.seed)};
  for (int i = 0; i < n_local(); ++i) {
    auto& c = cells_[i];
    if (c.patch.size() != L) throw Error(fmt::format("internal: cell {} patch is not {}", c.id, L), ExitCode::internal);
    // The model fills what is not set yet (fields, a NaN direction).
    if (c.fields.size() != names.size()) c.fields.assign(names.size(), Field::Constant(L * L, std::nan("")));
    model_->init_cell(c.id, c, ctx);
    measure_com(i, c.com);
    if (!std::isfinite(c.area0)) c.area0 = smooth_area(c.patch.phi, cfg_.grid.h);
    // A patch more than a point off the cell's centre of mass is centred on it
    // (a cell cut back to its Voronoi polygon), so that the window of the
    // process owning the centre holds the patch (docs/parallel.md).
    if (std::isfinite(c.com[0])) recentre(i, 1.0);
  }
  const int nch = model_->n_sum_channels();
  if (nch > 0) {
    model_sums_ = SumFields(cfg_.grid, nch, win);
    if (comm_->size() > 1) model_sums_.complete = timed_halo_exchange();
  }
  if (cfg_.scheme == Scheme::Implicit) implicit_setup();
  init_work();
  // A cell whose centre of mass is not in the block of its disc's centre.
  migrate();
  sums_current_ = false;
}

void Simulation::size_work(int i) {
  const int L = cells_[i].patch.size(), nch = model_->n_sum_channels();
  auto& w = work_[i];
  w = CellWork{};
  for (Field* f : {&w.w, &w.dw, &w.B, &w.dB, &w.others_w, &w.others_B}) f->setZero(L * L);
  if (nch > 0) {
    w.model_own.assign(nch, Field::Zero(L * L));
    w.model_sum.assign(nch, Field::Zero(L * L));
  }
}

void Simulation::init_work() {
  const int n = n_local();
  work_.assign(n, CellWork{});
  for (int i = 0; i < n; ++i) size_work(i);
  prepare_patch_sizes();
  krylov_iterations_.assign(n, 0);
  cell_residual_.assign(n, 0.0);
  cell_error_.assign(n, 0.0);
  cell_failure_.assign(n, "");
}

std::vector<std::string> Simulation::energy_names() const {
  std::vector<std::string> n;
  for (const auto& t : terms_) n.push_back(t->name());
  if (!model_->energy_name().empty()) n.push_back(model_->energy_name());
  return n;
}

void Simulation::measure_com(int i, std::array<double, 2>& com) const {
  // Weight max(phi, 0): the cell's interior, free of the far-field offset.
  const auto& c = cells_[i];
  const int L = c.patch.size();
  double sw = 0, sx = 0, sy = 0;
  for (int b = 0; b < L; ++b)
    for (int a = 0; a < L; ++a) {
      const double v = c.patch.phi[b * L + a];
      if (v > 0) {
        sw += v;
        sx += v * a;
        sy += v * b;
      }
    }
  if (sw <= 0) {
    com = {io::kNaN, io::kNaN};
    return;
  }
  com = {(c.patch.placement().ox + sx / sw) * cfg_.grid.h, (c.patch.placement().oy + sy / sw) * cfg_.grid.h};
}

void Simulation::advection_term(int i, Field& s1, Field& s2, Field& A) const {
  const Field& phi = cells_[i].patch.phi;
  const auto& w = work_[i];
  central4::advection12h(phi, w.vx, w.vy, cfg_.advection == AdvectionForm::Conservative, cells_[i].patch.size(), s1,
                         s2, A);
  A *= 1.0 / (12.0 * cfg_.grid.h);
  if (cfg_.advection == AdvectionForm::Corrected) {
    // Give back the change of int phi at the interface: A -= lambda (1 - phi^2).
    s1 = (1.0 - phi.square()).max(0.0);
    const double weight = s1.sum();
    if (weight > 0) A -= (A.sum() / weight) * s1;
  }
}

void Simulation::set_image_field(int i, bool passive) {
  // p = int x (dphi/dt)_CH: the moment of the whole change, int (1 + phi) U
  // with U the centre's velocity over the step (the weight max(phi, 0) of the
  // centre leaves out the far field, which the correction's own source
  // changes), less the advection's moment.
  auto& c = cells_[i];
  const int L = c.patch.size();
  const double h = cfg_.grid.h;
  const Field& phi = c.patch.phi;
  const double m = h * h * (phi + 1.0).sum();
  std::array<double, 2> p{m * c.velocity[0], m * c.velocity[1]};
  if (!passive && cfg_.v0 != 0.0) {
    // dphi/dt = Lap mu - v0 A: the advection's moment is -v0 times A's. For a
    // uniform velocity A = v . grad phi, whose moment is -v int (1 + phi); for
    // a field, A as the implicit step evaluates it. A lives on the interface:
    // no far field.
    const auto& w = work_[i];
    if (w.uniform_velocity) {
      p[0] -= cfg_.v0 * w.v[0] * m;
      p[1] -= cfg_.v0 * w.v[1] * m;
    } else if (w.vx.size() == phi.size() && w.vy.size() == phi.size()) {
      auto& s = scratch_[omp_get_thread_num()];
      advection_term(i, s.lap, s.rhs, s.adv);
      const auto ma = first_moment(s.adv, L, h);
      p[0] += cfg_.v0 * ma[0];
      p[1] += cfg_.v0 * ma[1];
    }
  }
  const auto e = image_field(p, L, cfg_.grid);
  const double f = seam_taper(phi, L, cfg_.image_taper / h);
  c.image_field = {f * e[0], f * e[1]};
}

void Simulation::recentre(int i, double tolerance) {
  auto& c = cells_[i];
  const int L = c.patch.size();
  const double h = cfg_.grid.h;
  const double ex = c.com[0] / h - c.patch.placement().ox - L / 2, ey = c.com[1] / h - c.patch.placement().oy - L / 2;
  if (std::abs(ex) <= tolerance && std::abs(ey) <= tolerance) return;
  const int dx = int(std::lround(ex)), dy = int(std::lround(ey));
  if (dx == 0 && dy == 0) return;
  std::vector<Field*> f;
  for (auto& x : c.fields) f.push_back(&x);
  for (Field* x : {&c.phi_prev, &c.phi_prev2})
    if (x->size() == c.patch.phi.size()) f.push_back(x);
  for (auto& x : c.fields_prev)
    if (x.size() == c.patch.phi.size()) f.push_back(&x);
  c.patch.shift(dx, dy, f, scratch_[omp_get_thread_num()].tmp);
}

void Simulation::step() {
  failure_kept_state_ = failure_patch_edge_ = false;  // set where a failing implicit step has undone its try
  if (cfg_.scheme == Scheme::Implicit) {
    implicit_step(false, std::numeric_limits<double>::infinity());
  } else {
    stabilized_step();
  }
}

double Simulation::planned_tau() const {
  // BDF2's step ratio stays at most 2.
  return history_ >= 1 ? std::min(tau_next_, 2.0 * tau_prev_) : tau_next_;
}

double Simulation::landing_cap(double remaining) const {
  // Land on the target: the last step takes what is left; when less than two
  // steps are left, two equal ones (no sliver of a step before the target).
  const double proposal = planned_tau();
  return remaining > proposal && remaining < 2.0 * proposal ? 0.5 * remaining : remaining;
}

long Simulation::advance_to(double t_target, long max_steps) {
  long taken = 0;
  const double slack = 1e-12 * std::max(1.0, std::abs(t_target));
  if (cfg_.scheme != Scheme::Implicit) {
    const long end = std::lround(t_target / cfg_.tau);
    while (step_ < end && (max_steps < 0 || taken < max_steps)) stabilized_step(), ++taken;
    return taken;
  }
  while (t_ < t_target - slack && (max_steps < 0 || taken < max_steps)) {
    const double remaining = t_target - t_;
    const double cap = landing_cap(remaining);
    const double before = t_;
    implicit_step(false, cap);
    if (std::abs(t_ - t_target) <= slack || (cap == remaining && t_ - before >= remaining)) t_ = t_target;
    ++taken;
  }
  return taken;
}

void Simulation::relax(double duration, const std::function<void(double)>& progress) {
  if (cfg_.scheme == Scheme::Implicit) {
    // Passive steps with their own time and history; the run then starts
    // afresh (backward Euler, numerics.tau_start) at t = 0.
    const double t_run = t_;
    const long step_run = step_;
    history_ = 0;
    double t = 0;
    while (t < duration * (1 - 1e-12)) {
      const double remaining = duration - t;
      const double cap = landing_cap(remaining);
      try {
        implicit_step(true, cap);
      } catch (const RuntimeFailure& e) {
        throw RuntimeFailure(std::string("during init.relax_time: ") + e.what());
      }
      t += tau_prev_;
      if (progress) progress(std::min(t, duration));
    }
    t_ = t_run;
    step_ = step_run;
    history_ = 0;
    tau_next_ = cfg_.implicit.adaptive ? cfg_.implicit.tau_start : cfg_.tau;
    for (auto& c : cells_) c.velocity = {0, 0};
    return;
  }
  const long steps = std::lround(duration / cfg_.tau);
  for (long k = 0; k < steps; ++k) {
    ensure_sums();
    const int n = n_local();
    std::vector<std::string> fail(n);
#pragma omp parallel for schedule(dynamic, 1)
    for (int i = 0; i < n; ++i) update_cell(i, true, fail[i]);
    sums_current_ = false;
    if (const auto f = agree_failure(fail); !f.empty()) throw RuntimeFailure("during init.relax_time: " + f);
    migrate();
  }
  for (auto& c : cells_) c.velocity = {0, 0};
}

double Simulation::mean_krylov_iterations() const {
  double s = 0;
  for (int k : krylov_iterations_) s += k;
  return krylov_iterations_.empty() ? 0.0 : s / krylov_iterations_.size();
}

void Simulation::fft_only_pass() {
  const int n = n_local();
  for (const auto& c : cells_)
    if (c.patch.size() != solver_->size())
      throw Error(fmt::format("internal: fft_only_pass needs every patch at {} points (cell {} has {})",
                              solver_->size(), c.id, c.patch.size()),
                  ExitCode::internal);
#pragma omp parallel for schedule(dynamic, 1)
  for (int i = 0; i < n; ++i) {
    auto& s = scratch_[omp_get_thread_num()];
    s.rhs = cells_[i].patch.phi;
    solver_->transforms_only(s.rhs, omp_get_thread_num());
  }
}

std::map<std::string, double> Simulation::energies() {
  ensure_sums();
  const int n = n_local();
  const auto names = energy_names();
  const int nt = int(terms_.size());
  std::vector<double> e(std::size_t(n) * names.size(), 0.0);
#pragma omp parallel for schedule(dynamic, 1)
  for (int i = 0; i < n; ++i) {
    const CellView v{cells_[i], work_[i], cfg_.grid};
    for (int k = 0; k < nt; ++k) e[std::size_t(i) * names.size() + k] = terms_[k]->energy(v);
    if (int(names.size()) > nt) e[std::size_t(i) * names.size() + nt] = model_->energy(v);
  }
  // Exact sums: the same whatever the split of the cells between processes.
  const auto sums = exact_sums(*comm_, e.data(), n, int(names.size()), n_cells());
  std::map<std::string, double> out;
  for (std::size_t k = 0; k < names.size(); ++k) out[names[k]] = sums[k];
  return out;
}

double Simulation::total_energy() {
  const auto e = energies();
  double s = 0;
  for (const auto& name : energy_names()) s += e.at(name);
  return s;
}

Field Simulation::local_jacobian(int k, const std::string& term) {
  ensure_sums();
  const CellView v{cells_[k], work_[k], cfg_.grid};
  Field jac = Field::Zero(cells_[k].patch.phi.size());
  for (const auto& t : terms_)
    if (term.empty() || t->name() == term) t->add_local_jacobian(v, jac);
  return jac;
}

Field Simulation::chemical_potential(int k, const std::string& term) {
  ensure_sums();
  const auto& cell = cells_[k];
  const CellView v{cell, work_[k], cfg_.grid};
  const int L = cell.patch.size();
  Field mu = Field::Zero(L * L);
  double kappa = 0, linear = 0;
  for (const auto& t : terms_) {
    if (!term.empty() && t->name() != term) continue;
    t->add_explicit_mu(v, mu);
    kappa += t->implicit_kappa();
    linear += t->implicit_linear();
  }
  if (term.empty() || term == model_->energy_name()) model_->add_mu(v, mu);
  Field lap;
  laplacian(cell.patch.phi, L, cfg_.grid.h, lap);
  mu += linear * cell.patch.phi - kappa * lap;
  return mu;
}

}  // namespace cellfield::solver
