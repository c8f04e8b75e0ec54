// Analysis references: the summary.json of each analysis command on a fixed
// input (the EpiTools segmentation shipped in data/, trajectories constructed
// here from deterministic formulas), compared number by number with
// tests/reference/data/analysis/<case>.json (docs/testing.md). The solver plays
// no part, so these stay valid whatever the time stepping does.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <string>

#include "cellfield/io/trajectory.hpp"
#include "e2e/run_cli.hpp"
#include "reference/reference.hpp"
#include "synthetic.hpp"
#include "synthetic_runs.hpp"
#include "temp_dir.hpp"

using namespace cellfield;

namespace {

// Analysis of fixed inputs is deterministic (bitwise, whatever the thread
// count); the tolerance leaves room for another compiler's rounding only.
constexpr double kRelTol = 1e-9;

// Runs `cellfield ARGS --out DIR --no-figures` and returns DIR/summary.json
// flattened, without what names the input's path.
test::RefValues summary_of(const std::string& args, const std::string& dir) {
  const auto r = test::run_cli(args + " --no-figures --out " + dir);
  EXPECT_EQ(r.code, 0) << args << "\n" << r.output;
  std::ifstream in(dir + "/summary.json");
  EXPECT_TRUE(in.good()) << dir;
  test::RefValues v;
  if (!in) return v;
  test::flatten_json(nlohmann::json::parse(in), "", v);
  for (auto it = v.begin(); it != v.end();) {
    const auto* s = std::get_if<std::string>(&it->second);
    it = s && s->find('/') != std::string::npos ? v.erase(it) : std::next(it);
  }
  return v;
}

// `cellfield ARGS`'s summary.json (written into tmp/CASE) against
// tests/reference/data/analysis/CASE.json; `what` describes the run.
void check_summary(const std::string& ref_case, const std::string& args, const synth::TempDir& tmp,
                   const std::string& what) {
  test::check_reference("analysis/" + ref_case, summary_of(args, tmp.file(ref_case)), kRelTol, what);
}

// A disordered periodic monolayer: 64 sites of a jittered 8 x 8 lattice on
// 128 x 128 points (h = 0.5), Voronoi cells with tanh profiles, three frames
// moving by a fixed small shift per frame. The jitter comes from mt19937 (the
// same sequence on every platform), 0.3 of the spacing at most.
std::string write_voronoi_run(const synth::TempDir& tmp) {
  const std::string path = tmp.file("voronoi.h5");
  const int nx = 128, ny = 128, half = 14;
  const double h = 0.5, a = 16.0;
  std::mt19937 rng(17);
  auto u = [&] { return double(rng()) / 4294967296.0 - 0.5; };
  std::vector<std::array<double, 2>> base;
  for (int r = 0; r < 8; ++r)
    for (int c = 0; c < 8; ++c)
      base.push_back({(c + 0.5 + 0.5 * (r % 2)) * a + 0.6 * a * u(), (r + 0.5) * a + 0.6 * a * u()});
  io::TrajectoryWriter w(path, synth::periodic_layout(nx, ny, h, int(base.size()), half), io::Params{});
  for (int k = 0; k < 3; ++k) {
    std::vector<std::array<double, 2>> sites = base;
    for (std::size_t i = 0; i < sites.size(); ++i) {
      sites[i][0] = std::fmod(sites[i][0] + 0.8 * k * std::cos(0.7 * double(i)) + nx, double(nx));
      sites[i][1] = std::fmod(sites[i][1] + 0.8 * k * std::sin(0.7 * double(i)) + ny, double(ny));
    }
    io::Frame f = synth::periodic_voronoi_frame(nx, ny, sites, h, 1.0, half);
    f.time = k * 0.5;
    f.step = k * 10;
    f.index = k;
    w.append(f);
  }
  w.close();
  return path;
}

}  // namespace

TEST(ReferenceAnalysis, CellsOfTheEpiToolsSegmentation) {
  synth::TempDir tmp;
  const std::string image = std::string(CELLFIELD_SOURCE_DIR) + "/data/epitools/test_image-projected-segmented.tif";
  check_summary("cells_epitools", "analyze cells " + image, tmp,
                "cellfield analyze cells data/epitools/test_image-projected-segmented.tif: summary.json");
}

TEST(ReferenceAnalysis, CellsOfADisorderedPeriodicMonolayer) {
  synth::TempDir tmp;
  check_summary("cells_voronoi", "analyze cells " + write_voronoi_run(tmp), tmp,
                "cellfield analyze cells of 3 frames of 64 jittered periodic Voronoi cells "
                "(tests/reference/test_analysis_reference.cpp): summary.json");
}

TEST(ReferenceAnalysis, DefectsOfAMovingPair) {
  synth::TempDir tmp;
  check_summary("defects_moving_pair", "analyze defects " + synth::write_periodic_run(tmp), tmp,
                "cellfield analyze defects of 400 elongated cells around a moving +1/2 and a -1/2 "
                "(tests/unit/defects_flow/synthetic_runs.hpp): summary.json");
}

TEST(ReferenceAnalysis, FlowOfAVortexLattice) {
  synth::TempDir tmp;
  check_summary("flow_vortex_lattice", "analyze flow " + synth::write_periodic_run(tmp), tmp,
                "cellfield analyze flow of 400 cells moving as a vortex lattice "
                "(tests/unit/defects_flow/synthetic_runs.hpp): summary.json");
}
