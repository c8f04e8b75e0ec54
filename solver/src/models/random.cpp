// Random model (Loewe et al. 2020): v_i = (cos theta_i, sin theta_i), uniform
// over the cell, with d theta_i = sqrt(2 D_r) dW_i (one counter-based stream
// per cell). The Wiener path is drawn on a fixed time grid, independent of the
// steps taken (docs/models.md, "Random model: the noise"), or, as option
// "per-step", one increment per step.
#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "builtin.hpp"
#include "cellfield/solver/rng.hpp"

namespace cellfield::solver::models {

namespace {

class RandomModel final : public ActivityModel {
 public:
  explicit RandomModel(const io::Params& p)
      : dr_(p.real("random.D_r")), per_step_(p.text("random.noise") == "per-step"), dt_(p.real("random.noise_dt")) {}
  std::string name() const override { return "random"; }
  void init_cell(int i, CellState& cell, const ModelContext& ctx) const override {
    // Initial direction: given (init.file column theta) or uniform on [0, 2 pi)
    // from the cell's own stream (counter -1).
    if (!std::isfinite(cell.theta)) cell.theta = 2.0 * M_PI * uniform01(hash3(ctx.seed, std::uint64_t(i), ~0ull));
  }
  void velocity(int, const CellView& c, CellWork& work) const override {
    work.uniform_velocity = true;
    work.v = {std::cos(c.cell.theta), std::sin(c.cell.theta)};
  }
  void advance(int i, CellState& cell, const CellView&, const ModelContext& ctx) const override {
    if (dr_ == 0.0) return;
    if (per_step_) {
      cell.theta += std::sqrt(2.0 * dr_ * ctx.tau) * normal(ctx.seed, std::uint64_t(i), std::uint64_t(ctx.step));
      return;
    }
    // The path is linear between the grid times k dt, with increment
    // sqrt(2 D_r dt) N_k over [k dt, (k+1) dt]; a step [t0, t1] adds the part
    // of each increment its interval overlaps.
    const double t0 = ctx.t, t1 = ctx.t + ctx.tau, rate = std::sqrt(2.0 * dr_ / dt_);
    const long k0 = long(std::floor(t0 / dt_)), k1 = long(std::floor(t1 / dt_));
    double dtheta = 0.0;
    for (long k = k0; k <= k1; ++k) {
      const double overlap = std::min(t1, (k + 1) * dt_) - std::max(t0, k * dt_);
      if (overlap > 0.0) dtheta += rate * overlap * normal(ctx.seed, std::uint64_t(i), std::uint64_t(k));
    }
    cell.theta += dtheta;
  }
  void finish_step(int i, CellState& cell, const CellView& c, const ModelContext& ctx) const override {
    advance(i, cell, c, ctx);
  }

 private:
  double dr_;
  bool per_step_;
  double dt_;
};

}  // namespace

ModelEntry random_entry() {
  return {"random", "constant-speed self-propulsion with rotational diffusion (Loewe et al. 2020)",
          [](io::ParamRegistry& r) {
            r.real("random.D_r", 0.1, 0.0, 1e6, "1/time", "rotational diffusion coefficient of the direction theta");
            r.text("random.noise", "time-grid", {"time-grid", "per-step"},
                   "how the Wiener path of theta is drawn: on a fixed time grid (random.noise_dt), the same "
                   "whatever steps the solver takes, or one increment per step");
            r.real("random.noise_dt", 0.01, 1e-6, 1e3, "time", "time grid of the rotational noise (time-grid)");
          },
          [](const io::Params& p, const SimConfig&) -> std::unique_ptr<ActivityModel> {
            return std::make_unique<RandomModel>(p);
          }};
}

}  // namespace cellfield::solver::models
