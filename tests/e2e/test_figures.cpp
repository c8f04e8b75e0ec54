// Every figure of a tiny demo (simulation, `analyze cells`, `analyze defects`
// and `analyze flow` when the binary has them, a 1 x 2 sweep) is a valid PNG of
// the size its script asks for, and not blank. PNGs are read by matplotlib in
// Debian's python3 (the interpreter the apps use); without one the test skips.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "e2e/run_cli.hpp"
#include "temp_dir.hpp"

namespace fs = std::filesystem;
using cellfield::synth::TempDir;

namespace {

using Result = cellfield::test::CliResult;
// A shell command line (stdout and stderr together), `cellfield ARGS`.
Result sh(const std::string& cmd) { return cellfield::test::run_command(cmd); }
Result run(const std::string& args) { return cellfield::test::run_cli(args); }

// The first python3 that imports matplotlib and numpy (as the apps choose), or "".
std::string find_python() {
  std::vector<std::string> c;
  if (const char* e = std::getenv("CELLFIELD_PYTHON"); e && *e) c.emplace_back(e);
  c.emplace_back("/usr/bin/python3");
  c.emplace_back("python3");
  for (const auto& py : c)
    if (sh(py + " -c 'import matplotlib, numpy' >/dev/null").code == 0) return py;
  return "";
}

struct Image {
  int width = 0, height = 0;
  double ink = 0;   // fraction of pixels that are not (nearly) white
  int colours = 0;  // distinct colours (capped)
};

// Reads every PNG with matplotlib; one line per file: path width height ink colours.
std::map<std::string, Image> read_pngs(const std::string& py, const std::vector<fs::path>& files, const TempDir& tmp) {
  const std::string script = tmp.file("read_pngs.py");
  std::ofstream(script) << "import sys\nimport numpy as np\nimport matplotlib.image as mpimg\n"
                           "for p in sys.argv[1:]:\n"
                           "    a = mpimg.imread(p)\n"  // raises on an invalid PNG
                           "    assert a.ndim == 3 and a.shape[2] in (3, 4), a.shape\n"
                           "    rgb = a[:, :, :3]\n"
                           "    ink = float(np.mean(np.any(rgb < 0.95, axis=2)))\n"
                           "    q = np.round(rgb * 255).astype(np.int64)\n"
                           "    key = q[:, :, 0] * 65536 + q[:, :, 1] * 256 + q[:, :, 2]\n"
                           "    print(p, a.shape[1], a.shape[0], ink, min(len(np.unique(key)), 1000))\n";
  std::string cmd = py + " " + script;
  for (const auto& f : files) cmd += " '" + f.string() + "'";
  const Result r = sh(cmd);
  EXPECT_EQ(r.code, 0) << r.output;
  std::map<std::string, Image> out;
  std::istringstream is(r.output);
  std::string path;
  Image im;
  while (is >> path >> im.width >> im.height >> im.ink >> im.colours) out[path] = im;
  return out;
}

}  // namespace

TEST(Figures, DemoFiguresAreValidNonBlankImages) {
  const std::string py = find_python();
  if (py.empty()) GTEST_SKIP() << "no python3 with matplotlib and numpy";
  TempDir tmp;
  const std::string cfg = tmp.file("demo.toml");
  std::ofstream(cfg) << "[domain]\nlx = 24.0\nly = 24.0\n[numerics]\npatch_size = 64\n[init]\n"
                        "n_cells = 9\npacking = 0.6\nrelax_time = 0.0\n[physics]\nv0 = 1.0\n"
                        "[run]\nt_end = 1.0\n[output]\ndt = 0.25\n";
  ASSERT_EQ(run("run " + cfg + " --out " + tmp.file("run") + " -q --threads 2").code, 0);
  const std::string traj = tmp.file("run/trajectory.h5");
  setenv("CELLFIELD_PYTHON", py.c_str(), 1);

  // Figure -> expected size in pixels (figsize x 150 dpi in cellfield_plot.py).
  std::map<std::string, std::pair<int, int>> expected;
  const Result cells = run("analyze cells " + traj + " --out " + tmp.file("cells"));
  ASSERT_EQ(cells.code, 0) << cells.output;
  for (const char* f : {"pq.png", "kgamma.png", "msd.png"}) expected[tmp.file("cells/") + f] = {750, 540};
  expected[tmp.file("cells/cellmap.png")] = {960, 840};
  expected[tmp.file("cells/tracks.png")] = {810, 750};
  expected[tmp.file("cells/frames.png")] = {810, 1215};  // five panels (a simulation: cover and overlap first)
  // The phase fields of the last frame (read from the trajectory with h5py).
  if (sh(py + " -c 'import h5py' >/dev/null 2>&1").code == 0) expected[tmp.file("cells/phasefields.png")] = {960, 900};

  const std::string help = run("analyze --help").output;
  if (help.find("defects") != std::string::npos) {
    const Result d = run("analyze defects " + traj + " --out " + tmp.file("defects"));
    ASSERT_EQ(d.code, 0) << d.output;
    expected[tmp.file("defects/director_defects.png")] = {1140, 840};
    expected[tmp.file("defects/defect_speeds.png")] = {750, 540};
    expected[tmp.file("defects/defect_motion.png")] = {1260, 720};
  }
  if (help.find("flow") != std::string::npos) {
    const Result f = run("analyze flow " + traj + " --out " + tmp.file("flow"));
    ASSERT_EQ(f.code, 0) << f.output;
    expected[tmp.file("flow/vorticity_correlation.png")] = {750, 540};
    expected[tmp.file("flow/strain_maps.png")] = {1260, 570};
  }
  // The sweep's phase diagram.
  std::ofstream(tmp.file("sweep.toml"))
      << "base = \"demo.toml\"\nset = [\"run.t_end=0.5\"]\n[[axis]]\nkey = \"physics.v0\"\n"
         "values = [0.5, 1.0]\n";
  const Result s = run("sweep " + tmp.file("sweep.toml") + " --out " + tmp.file("sweep") + " --jobs 2");
  ASSERT_EQ(s.code, 0) << s.output;
  expected[tmp.file("sweep/phase_diagram.png")] = {960, 720};
  expected[tmp.file("sweep/defects_vs_activity.png")] = {1350, 570};

  std::vector<fs::path> files;
  for (const auto& [f, size] : expected) {
    EXPECT_TRUE(fs::exists(f)) << f << " not written";
    if (fs::exists(f)) files.emplace_back(f);
  }
  const auto images = read_pngs(py, files, tmp);
  for (const auto& f : files) {
    const auto it = images.find(f.string());
    ASSERT_NE(it, images.end()) << f << " unreadable";
    const Image& im = it->second;
    EXPECT_EQ(im.width, expected[f.string()].first) << f;
    EXPECT_EQ(im.height, expected[f.string()].second) << f;
    // Axes, labels and data cover more than 1 % of the canvas; a blank or
    // single-colour canvas fails.
    EXPECT_GT(im.ink, 0.01) << f;
    EXPECT_LT(im.ink, 0.99) << f;
    EXPECT_GT(im.colours, 8) << f;
  }
}
