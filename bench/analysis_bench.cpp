// Frames per second of the per-frame cell analysis (geometry, neighbours,
// vertices, psi6) on the EpiTools image and on a constructed 100-cell periodic
// simulation frame, with 1 and 2 OpenMP threads. Reading and decoding the
// input is outside the timed loop.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include <omp.h>

#include "cellfield/analysis/cell_analysis.hpp"
#include "cellfield/io/label_image.hpp"
#include "synthetic.hpp"

using namespace cellfield;

namespace {

double frames_per_second(const io::Frame& f, double seconds, std::size_t* vertices) {
  using clock = std::chrono::steady_clock;
  const analysis::CellAnalysisOptions opts;
  *vertices = analysis::analyze_frame(f, opts).topology.vertices.size();  // warm-up
  long n = 0;
  const auto t0 = clock::now();
  double elapsed = 0;
  do {
    const auto fa = analysis::analyze_frame(f, opts);
    if (fa.shapes.empty()) std::abort();
    ++n;
    elapsed = std::chrono::duration<double>(clock::now() - t0).count();
  } while (elapsed < seconds);
  return double(n) / elapsed;
}

}  // namespace

int main(int argc, char** argv) {
  const double seconds = argc > 1 ? std::atof(argv[1]) : 2.0;
  std::vector<std::pair<std::string, io::Frame>> cases;
  const std::string epi = std::string(CELLFIELD_SHARED_DATA) + "/epitools/test_image-projected-segmented.tif";
  if (std::filesystem::exists(epi)) {
    cases.emplace_back("EpiTools image (206x199 px, 94 cells)",
                       io::frame_from_labels(io::read_label_image(epi), {}, 0, epi));
  } else {
    std::printf("EpiTools image not found at %s: skipped\n", epi.c_str());
  }
  // 100 cells, ~350 grid points each, tanh interfaces of width 1.5 points.
  const auto sites = synth::periodic_hex_sites(10, 10, 200, 174, 4.5, 2.5);
  cases.emplace_back("periodic simulation frame (200x174, 100 cells)",
                     synth::periodic_voronoi_frame(200, 174, sites, 1.0, 1.5, 20));
  std::printf("%-50s %8s %12s %9s\n", "case", "threads", "frames/s", "vertices");
  for (const auto& [name, frame] : cases)
    for (int threads : {1, 2}) {
      omp_set_num_threads(threads);
      std::size_t nv = 0;
      const double fps = frames_per_second(frame, seconds, &nv);
      std::printf("%-50s %8d %12.1f %9zu\n", name.c_str(), threads, fps, nv);
    }
  return 0;
}
