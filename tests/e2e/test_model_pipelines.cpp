// A short simulation of each activity model goes through the whole analysis
// pipeline (cells, defects, flow, VTK export): every summary number it reports
// is finite, and the cell and defect summaries agree with
// tests/reference/data/pipelines/<model>.json (docs/testing.md). The runs use
// the stabilized scheme (fixed steps), whose numbers do not move when the
// default scheme is tuned.
#include <gtest/gtest.h>
#include <unistd.h>
#include <sys/wait.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "e2e/run_cli.hpp"
#include "reference/reference.hpp"

namespace fs = std::filesystem;

namespace {
int run(const std::string& args, std::string* out = nullptr) {
  const auto r = cellfield::test::run_cli(args);
  if (out) *out = r.output;
  return r.code;
}

void expect_finite(const nlohmann::json& j, const std::vector<std::string>& keys, const std::string& what) {
  for (const auto& k : keys) {
    ASSERT_TRUE(j.contains(k)) << what << ": missing key " << k;
    if (j[k].is_number()) EXPECT_TRUE(std::isfinite(j[k].get<double>())) << what << ": " << k << " = " << j[k];
  }
}

struct Case {
  std::string model, tau;
  double v0;
};
}  // namespace

class ModelPipeline : public ::testing::TestWithParam<Case> {};

TEST_P(ModelPipeline, RunsEndToEndWithFiniteOutputs) {
  const auto c = GetParam();
  const fs::path dir = fs::temp_directory_path() / ("cf_pipeline_" + c.model + "_" + std::to_string(getpid()));
  fs::remove_all(dir);
  std::string log;
  const std::string set =
      " --set domain.lx=24 --set domain.ly=24 --set numerics.patch_size=96 --set init.n_cells=9"
      " --set init.packing=0.9 --set init.relax_time=0.02 --set run.t_end=0.1"
      " --set output.dt=0.02 --set output.checkpoint_dt=0 --set model.name=" +
      c.model + " --set numerics.tau=" + c.tau + " --set physics.v0=" + std::to_string(c.v0) +
      " --set numerics.scheme=stabilized";
  ASSERT_EQ(run("run --quiet --out " + (dir / "run").string() + set, &log), 0) << log;
  const std::string traj = (dir / "run" / "trajectory.h5").string();
  ASSERT_EQ(run("analyze cells " + traj + " --no-figures --out " + (dir / "cells").string(), &log), 0) << log;
  ASSERT_EQ(run("analyze defects " + traj + " --no-figures --out " + (dir / "defects").string(), &log), 0) << log;
  ASSERT_EQ(run("analyze flow " + traj + " --no-figures --out " + (dir / "flow").string(), &log), 0) << log;
  ASSERT_EQ(run("export-vtk " + traj + " --out " + (dir / "vtk").string(), &log), 0) << log;
  auto load = [&](const fs::path& p) {
    std::ifstream in(p);
    return nlohmann::json::parse(in);
  };
  const auto cells = load(dir / "cells" / "summary.json");
  expect_finite(cells, {"n_frames", "n_cells", "mean_q", "mu", "phase", "n_vertices", "mean_aspect_ratio"}, "cells");
  EXPECT_EQ(cells["n_frames"].get<int>(), 6);
  // The default for a trajectory is the tiling its phase fields define; these
  // cells, 0.1 time units after a clipped start, sit about 3 eps apart, so the
  // tiling (each region reaching 3.31 eps beyond its cell's zero level set)
  // joins them as the membrane relation does, while their interaction is about
  // 1 % of a touching contact (docs/analysis.md) and the interaction relation
  // finds fewer neighbours.
  EXPECT_EQ(cells["neighbour_relation"], "tiling");
  EXPECT_GT(cells["mean_q"].get<double>(), 1.0);
  ASSERT_EQ(
      run("analyze cells " + traj + " --no-figures --neighbours membrane --out " + (dir / "cells_membrane").string(),
          &log),
      0)
      << log;
  const auto membrane = load(dir / "cells_membrane" / "summary.json");
  EXPECT_EQ(membrane["neighbour_relation"], "membrane");
  EXPECT_GT(membrane["mean_q"].get<double>(), 1.0);
  ASSERT_EQ(run("analyze cells " + traj + " --no-figures --neighbours interaction --out " +
                    (dir / "cells_interaction").string(),
                &log),
            0)
      << log;
  const auto interaction = load(dir / "cells_interaction" / "summary.json");
  EXPECT_EQ(interaction["neighbour_relation"], "interaction");
  EXPECT_LE(interaction["mean_q"].get<double>(), cells["mean_q"].get<double>());
  const auto defects = load(dir / "defects" / "summary.json");
  expect_finite(defects, {"n_plus", "n_minus", "defect_density"}, "defects");
  cellfield::test::RefValues ref;
  for (const auto& [what, j] : {std::pair<std::string, const nlohmann::json*>{"cells", &cells}, {"defects", &defects}})
    cellfield::test::flatten_json(*j, what, ref);
  for (auto it = ref.begin(); it != ref.end();) {  // drop the paths of this run's files
    const auto* s = std::get_if<std::string>(&it->second);
    it = s && s->find('/') != std::string::npos ? ref.erase(it) : std::next(it);
  }
  // Fixed steps on one thread; the tolerance leaves room for another
  // compiler's rounding carried over the run and the analysis.
  cellfield::test::check_reference("pipelines/" + c.model, ref, 1e-6,
                                   "cellfield run (9 cells, 24 x 24 box, stabilized scheme, t = 0.1 after 0.02 of "
                                   "relaxation), then analyze cells and analyze defects: their summary.json "
                                   "(tests/e2e/test_model_pipelines.cpp)");
  const auto flow = load(dir / "flow" / "summary.json");
  ASSERT_TRUE(flow.contains("n_defects_in_strain_average"));
  EXPECT_TRUE(fs::exists(dir / "flow" / "vorticity_correlation.csv"));
  EXPECT_TRUE(fs::exists(dir / "vtk" / "cellfield.pvd"));
  fs::remove_all(dir);
}

INSTANTIATE_TEST_SUITE_P(AllModels, ModelPipeline,
                         ::testing::Values(Case{"random", "0.001", 2.4}, Case{"polar", "0.001", 2.4},
                                           Case{"nematic", "0.00025", 24.0}, Case{"elongation", "0.0001", 2.0}),
                         [](const auto& info) { return info.param.model; });
