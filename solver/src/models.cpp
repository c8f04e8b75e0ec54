#include "cellfield/solver/models.hpp"

#include <fmt/format.h>

#include "cellfield/io/error.hpp"
#include "models/builtin.hpp"

namespace cellfield::solver {

// The one list of activity models (each lives in solver/src/models/<name>.cpp).
const std::vector<ModelEntry>& model_registry() {
  static const std::vector<ModelEntry> registry = {
      models::random_entry(),
      models::elongation_entry(),
      models::polar_entry(),
      models::nematic_entry(),
  };
  return registry;
}

std::unique_ptr<ActivityModel> make_model(const io::Params& p, const SimConfig& cfg) {
  for (const auto& m : model_registry())
    if (m.name == cfg.model) return m.make(p, cfg);
  throw Error(fmt::format("{}: unknown model \"{}\"", p.source(), cfg.model));
}

}  // namespace cellfield::solver
