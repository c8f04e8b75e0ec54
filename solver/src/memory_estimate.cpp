#include "cellfield/solver/memory_estimate.hpp"

#include "cellfield/solver/decomposition.hpp"
#include "parallel/output.hpp"

#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <fstream>
#include <sstream>

#include "cellfield/io/error.hpp"
#include "cellfield/solver/models.hpp"

namespace cellfield::solver {

namespace {

// Resident size of the cellfield executable before any simulation array
// (libraries, HDF5 and FFTW state): 31 MiB measured on runs of 9 to 400
// cells (peak resident size minus their arrays).
constexpr double kProgramBytes = 32.0 * (1 << 20);

double read_number_file(const std::string& path) {
  std::ifstream in(path);
  std::string s;
  if (!(in >> s) || s == "max") return 0;
  try {
    return std::stod(s);
  } catch (const std::exception&) {
    return 0;
  }
}

}  // namespace

double MemoryEstimate::total() const { return per_cell_bytes + grid_bytes + transient_bytes + fixed_bytes; }

std::string MemoryEstimate::describe(int n_cells, int patch) const {
  return fmt::format(
      "about {} ({} cells of {} x {} points: {}; grid: {}; "
      "output buffers: {}; threads and program: {})",
      format_bytes(total()), cells > 0 ? long(cells) : long(n_cells), patch, patch, format_bytes(per_cell_bytes),
      format_bytes(grid_bytes), format_bytes(transient_bytes), format_bytes(fixed_bytes));
}

// The implicit scheme's arrays per cell (cell_state.hpp): the history phi^{n-1},
// phi^{n-2} and the fields at n-1; the step's phi^n, predictor and BDF2 base
// and the fields' copies of them; the iteration's map output, residual and
// their previous values, and Anderson's 2 x depth differences, each over phi
// and the fields.
double implicit_arrays(const SimConfig& cfg, double fields) {
  const double vec = 1 + fields;
  // The multigrid preconditioner: w'', on every level (4/3 of a patch in all)
  // the stiffness and the block inverses (single precision: half a double
  // array each), and the area constraint's rank-one vectors.
  const double multigrid = cfg.implicit.multigrid ? 1 + 2 * 4.0 / 3 * 0.5 + 2 : 0;
  return 2 + fields + 3 + 3 * fields + 4 * vec + 2.0 * cfg.implicit.anderson_depth * vec + multigrid;
}

MemoryEstimate estimate_memory(const io::Params& params, const SimConfig& cfg, int n_threads, int n_processes) {
  const double L2 = double(cfg.patch) * cfg.patch;
  // On several processes, one process's part (docs/parallel.md): up to twice
  // an even share of the cells, the sum fields on its window.
  double n = cfg.n_cells, sum_grid = double(cfg.grid.nx) * cfg.grid.ny;
  const double grid = sum_grid;
  if (n_processes > 1) {
    n = std::min(n, std::ceil(2.0 * n / n_processes));
    const Decomposition d(cfg.grid, cfg.patch, n_processes);
    double largest = 0;
    for (int r = 0; r < n_processes; ++r) largest = std::max(largest, double(d.window(r).w) * d.window(r).h);
    sum_grid = largest;
  }
  const auto model = make_model(params, cfg);
  const double fields = double(model->field_names().size());
  const double channels = double(model->n_sum_channels());
  // Per cell: the arrays of every scheme, the model's fields (state) and its
  // sum channels (own part and totals), a velocity field when the model has
  // fields (varying velocities), w'' for the linearized scheme.
  const double per_cell_arrays = kPerCellArrays + fields + 2 * channels + (fields > 0 ? 2 : 0) +
                                 (cfg.scheme == Scheme::Linearized ? 1 : 0) +
                                 (cfg.scheme == Scheme::Implicit ? implicit_arrays(cfg, fields) : 0);
  MemoryEstimate e;
  e.cells = n;
  e.per_cell_bytes = n * L2 * 8 * per_cell_arrays;
  // Sum fields (w and B, then the model's channels), a wall's distance field.
  // (in 64-bit fixed point), a wall's distance field (whole on every process).
  e.grid_bytes = sum_grid * 8 * (2 + channels) + grid * 8 * (cfg.confinement.kind != ConfinementKind::None ? 2 : 0);
  // Largest temporary: the chunk of cells of a checkpoint (phi and fields as
  // doubles, gathered, merged, then HDF5's buffers) or of a frame (floats,
  // copied once more into the writer's buffer) being written.
  const double chunk = std::min(n, double(kOutputChunk));
  const double checkpoint = chunk * L2 * 8 * (1 + fields) * 2;
  const double frame = chunk * L2 * 4 * (1 + fields) * 3;
  e.transient_bytes = std::max(checkpoint, frame);
  // Per thread: six scratch arrays, the FFT's real and complex buffers, the
  // multigrid's six arrays on every level (single precision).
  const double multigrid = cfg.scheme == Scheme::Implicit && cfg.implicit.multigrid ? 6 * 4.0 / 3 * 0.5 : 0;
  e.fixed_bytes = kProgramBytes + n_threads * L2 * 8 * (6 + 1 + 1 + multigrid);
  return e;
}

double available_memory_bytes() {
  double avail = 0;
  std::ifstream in("/proc/meminfo");
  std::string key;
  double kb = 0;
  std::string unit;
  while (in >> key >> kb >> unit)
    if (key == "MemAvailable:") {
      avail = kb * 1024;
      break;
    }
  // cgroup v2 (containers, Slurm): the limit minus what the group already uses.
  const double limit = read_number_file("/sys/fs/cgroup/memory.max");
  if (limit > 0) {
    const double room = std::max(0.0, limit - read_number_file("/sys/fs/cgroup/memory.current"));
    avail = avail > 0 ? std::min(avail, room) : room;
  }
  return avail;
}

std::string format_bytes(double b) {
  const char* units[] = {"B", "KiB", "MiB", "GiB", "TiB"};
  int u = 0;
  while (b >= 1024 && u < 4) b /= 1024, ++u;
  return u == 0 ? fmt::format("{:.0f} B", b) : fmt::format(b < 10 ? "{:.1f} {}" : "{:.0f} {}", b, units[u]);
}

double parse_memory_size(const std::string& text, const std::string& option) {
  std::size_t pos = 0;
  double x = 0;
  try {
    x = std::stod(text, &pos);
  } catch (const std::exception&) {
    pos = 0;
  }
  std::string unit = text.substr(pos);
  std::transform(unit.begin(), unit.end(), unit.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  if (!unit.empty() && unit.back() == 'b') unit.pop_back();
  if (unit.size() == 2 && unit[1] == 'i') unit.pop_back();  // GiB = G
  const double scale = unit.empty()  ? 1
                       : unit == "k" ? 1024.0
                       : unit == "m" ? 1024.0 * 1024
                       : unit == "g" ? 1024.0 * 1024 * 1024
                       : unit == "t" ? 1024.0 * 1024 * 1024 * 1024
                                     : 0;
  if (pos == 0 || scale == 0 || !(x > 0) || !std::isfinite(x))
    throw Error(fmt::format("{} '{}': expected a size such as 8G, 512M or 2000000000 (bytes)", option, text));
  return x * scale;
}

MemoryEstimate check_memory(const io::Params& params, const SimConfig& cfg, int n_threads, double limit_bytes,
                            int n_processes) {
  const MemoryEstimate e = estimate_memory(params, cfg, n_threads, n_processes);
  const double limit = limit_bytes > 0 ? limit_bytes : available_memory_bytes();
  if (limit > 0 && e.total() > limit)
    throw Error(
        fmt::format("the run needs {}, more than {} ({}); lower init.n_cells "
                    "or numerics.patch_size, or "
                    "{}",
                    e.describe(cfg.n_cells, cfg.patch), format_bytes(limit),
                    limit_bytes > 0 ? "--max-memory" : "the memory available on this machine",
                    limit_bytes > 0 ? "raise --max-memory" : "set --max-memory to override"));
  return e;
}

void check_cells_fit(const io::Params& params, const SimConfig& cfg) {
  if (cfg.init == InitMethod::File) return;  // radii from the file
  const double r_min = kMinStartRadiusInEps * cfg.eps;
  if (cfg.radius >= r_min) return;
  if (params.real("init.radius") > 0)
    throw Error(
        fmt::format("init.radius = {:.3g} is below {:.3g} ({} x "
                    "physics.eps): such cells vanish at once",
                    cfg.radius, r_min, kMinStartRadiusInEps));
  throw Error(
      fmt::format("init.n_cells = {} cells at init.packing = {} start as discs of radius "
                  "{:.3g}, below {:.3g} "
                  "({} x physics.eps): such cells vanish at once; lower init.n_cells, "
                  "raise init.packing "
                  "or enlarge the box (at most about {} cells here)",
                  cfg.n_cells, cfg.packing, cfg.radius, r_min, kMinStartRadiusInEps,
                  long(cfg.n_cells * (cfg.radius / r_min) * (cfg.radius / r_min))));
}

}  // namespace cellfield::solver
