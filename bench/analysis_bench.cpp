// Frames per second of the per-frame cell analysis (geometry, neighbours,
// vertices, psi6) on the EpiTools image and on a constructed 100-cell periodic
// simulation frame, with 1 and 2 OpenMP threads. Reading and decoding the
// input is outside the timed loop.
#include <omp.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>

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

// Milliseconds per frame of the two stages, to see where the time goes.
void stage_split(const io::Frame& f, double* geo_ms, double* topo_ms) {
  using clock = std::chrono::steady_clock;
  const int n = 20;
  const analysis::TopologyOptions topo = analysis::TopologyOptions{}.resolved(f.grid.h);
  std::vector<analysis::CellShape> shapes;
  auto t0 = clock::now();
  for (int i = 0; i < n; ++i) shapes = analysis::frame_shapes(f, analysis::border_margin(f.grid, topo));
  auto t1 = clock::now();
  for (int i = 0; i < n; ++i) analysis::frame_topology(f, shapes, topo);
  auto t2 = clock::now();
  *geo_ms = std::chrono::duration<double, std::milli>(t1 - t0).count() / n;
  *topo_ms = std::chrono::duration<double, std::milli>(t2 - t1).count() / n;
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
  std::printf("%-50s %8s %12s %9s %12s %12s\n", "case", "threads", "frames/s", "vertices", "geometry_ms",
              "topology_ms");
  for (const auto& [name, frame] : cases)
    for (int threads : {1, 2}) {
      omp_set_num_threads(threads);
      std::size_t nv = 0;
      const double fps = frames_per_second(frame, seconds, &nv);
      double g = 0, t = 0;
      stage_split(frame, &g, &t);
      std::printf("%-50s %8d %12.1f %9zu %12.2f %12.2f\n", name.c_str(), threads, fps, nv, g, t);
    }
  // A movie: analyze_cells analyses batches of frames in parallel.
  {
    const synth::VectorSource movie(synth::translated_lattice_movie(16, 200, 174, 10, 10, 1.0, 1.5, 20, 1.3, 1.0),
                                    true);
    for (int threads : {1, 2}) {
      omp_set_num_threads(threads);
      const auto t0 = std::chrono::steady_clock::now();
      const auto res = analysis::analyze_cells(movie, {});
      const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      std::printf("%-50s %8d %12.1f %9s\n", "analyze_cells, 16-frame 100-cell periodic movie", threads, 16 / s,
                  res.summary["n_vertices"].dump().c_str());
    }
  }
  return 0;
}
