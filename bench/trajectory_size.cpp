// Size of a trajectory's frames in the two storages of the level sets
// (docs/file-format.md) and the error of the compact one. Reads every frame of
// TRAJ (either storage), writes it once with full and once with compact level
// sets (next to OUT_PREFIX), and prints the bytes per cell per frame of both,
// the largest error of phi and of the model fields after the compact round
// trip (against the frames as read; tolerance 0.01, the default), and what
// 1e4 cells over 1000 frames
// would take.
//   trajectory_size TRAJ.h5 [OUT_PREFIX [TOLERANCE]]   (TOLERANCE: output.level_set_tolerance, 0.01)
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>

#include "cellfield/io/trajectory.hpp"

using namespace cellfield;
namespace fs = std::filesystem;

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: trajectory_size TRAJ.h5 [OUT_PREFIX [TOLERANCE]]\n");
    return 2;
  }
  const std::string in = argv[1],
                    prefix = argc > 2 ? argv[2] : (fs::temp_directory_path() / "trajectory_size").string();
  const double tol = argc > 3 ? std::stod(argv[3]) : io::TrajectoryLayout{}.level_set_tolerance;
  io::TrajectoryReader r(in);
  const int F = r.n_frames(), N = r.layout().n_cells, L = r.layout().patch_size;
  double bytes[2] = {0, 0};
  const io::LevelSetStorage kinds[2] = {io::LevelSetStorage::full, io::LevelSetStorage::compact};
  for (int s = 0; s < 2; ++s) {
    const std::string out = prefix + (s == 0 ? "_full.h5" : "_compact.h5");
    {
      io::TrajectoryLayout lay = r.layout();
      lay.level_sets = kinds[s];
      lay.level_set_tolerance = tol;
      io::TrajectoryWriter w(out, lay, io::Params{});
      for (int k = 0; k < F; ++k) w.append(r.read(k));
    }
    bytes[s] = double(fs::file_size(out));
  }
  io::TrajectoryReader c(prefix + "_compact.h5");
  double err_phi = 0, err_inside = 0, err_field = 0;
  for (int k = 0; k < F; ++k) {
    const auto a = r.read(k), b = c.read(k);
    for (int i = 0; i < N; ++i) {
      const double far = io::far_field_value(a.cells[i].phi.data(), L);
      for (std::size_t j = 0; j < a.cells[i].phi.size(); ++j) {
        const double e = std::abs(double(b.cells[i].phi[j]) - a.cells[i].phi[j]);
        err_phi = std::max(err_phi, e);
        if (std::abs(a.cells[i].phi[j] - far) > 2 * tol) err_inside = std::max(err_inside, e);
      }
      for (const auto& [name, v] : a.cells[i].fields)
        for (std::size_t j = 0; j < v.size(); ++j)
          err_field = std::max(err_field, std::abs(double(b.cells[i].fields.at(name)[j]) - v[j]));
    }
  }
  std::printf("%s: %d frames, %d cells, %d x %d patches, %zu fields; tolerance %g\n", in.c_str(), F, N, L, L,
              r.layout().cell_fields.size(), tol);
  for (int s = 0; s < 2; ++s)
    std::printf("  %-8s %12.0f bytes  %10.1f bytes per cell per frame  -> 1e4 cells x 1000 frames: %8.1f GB\n",
                s == 0 ? "full" : "compact", bytes[s], bytes[s] / (double(F) * N),
                bytes[s] / (double(F) * N) * 1e7 / 1e9);
  std::printf(
      "  compact round trip: max |phi error| %.3g (bound: tolerance + 2^-15; where |phi - far field| > 2 tolerance: "
      "%.3g), max field error %.3g\n",
      err_phi, err_inside, err_field);
  return 0;
}
