// Random model (Loewe et al. 2020): v_i = (cos theta_i, sin theta_i), uniform
// over the cell, with d theta_i = sqrt(2 D_r) dW_i (Euler-Maruyama, one
// counter-based stream per cell).
#include <cmath>

#include "builtin.hpp"
#include "cellfield/solver/rng.hpp"

namespace cellfield::solver::models {

namespace {

class RandomModel final : public ActivityModel {
 public:
  explicit RandomModel(const io::Params& p) : dr_(p.real("random.D_r")) {}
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
    cell.theta += std::sqrt(2.0 * dr_ * ctx.tau) * normal(ctx.seed, std::uint64_t(i), std::uint64_t(ctx.step));
  }
  void finish_step(int i, CellState& cell, const CellView& c, const ModelContext& ctx) const override {
    advance(i, cell, c, ctx);
  }

 private:
  double dr_;
};

}  // namespace

ModelEntry random_entry() {
  return {"random", "constant-speed self-propulsion with rotational diffusion (Loewe et al. 2020)",
          [](io::ParamRegistry& r) {
            r.real("random.D_r", 0.1, 0.0, 1e6, "1/time", "rotational diffusion coefficient of the direction theta");
          },
          [](const io::Params& p, const SimConfig&) -> std::unique_ptr<ActivityModel> {
            return std::make_unique<RandomModel>(p);
          }};
}

}  // namespace cellfield::solver::models
