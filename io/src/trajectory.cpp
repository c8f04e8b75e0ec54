#include "cellfield/io/trajectory.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <cstdio>
#include <filesystem>

#include "cellfield/io/error.hpp"
#include "hdf5_util.hpp"

namespace cellfield::io {

using h5::Handle;

namespace {

herr_t collect_names(hid_t, const char* name, const H5L_info_t*, void* data) {
  static_cast<std::vector<std::string>*>(data)->push_back(name);
  return 0;
}

Handle make_fapl_latest() {
  Handle fapl(H5Pcreate(H5P_FILE_ACCESS));
  H5Pset_libver_bounds(fapl, H5F_LIBVER_LATEST, H5F_LIBVER_LATEST);
  return fapl;
}

void write_params(hid_t file, const Params& params) {
  Handle g(h5::check_write(H5Gcreate2(file, "parameters", H5P_DEFAULT, h5::untimed_group_plist(), H5P_DEFAULT), file,
                           "cannot create /parameters"));
  h5::write_attr(g, "toml", params.to_toml());
  for (const auto& kv : params.values()) {
    const std::string& k = kv.first;  // not a structured binding: clang 14 cannot capture those
    const ParamValue& v = kv.second;
    std::visit(
        [&](const auto& x) {
          using T = std::decay_t<decltype(x)>;
          if constexpr (std::is_same_v<T, bool>) {
            h5::write_attr(g, k, long(x));
          } else {
            h5::write_attr(g, k, x);
          }
        },
        v);
  }
}

// --- Compact level sets (docs/file-format.md) -------------------------------
// Quantum of one patch: the smallest power of two >= kLevelSetQuantum with
// every |value| <= 32767 quantum, so that values become int16 and decode as
// q * quantum exactly.
float patch_quantum(const float* v, std::size_t n) {
  float m = 0;
  for (std::size_t j = 0; j < n; ++j) m = std::max(m, std::abs(v[j]));
  float s = kLevelSetQuantum;
  while (m > 32767.0f * s) s *= 2;  // stops at the latest when 32767 s overflows to inf
  return s;
}
std::int16_t quantise(float v, float s) { return std::int16_t(std::lrint(v / s)); }

struct Box {
  int a0 = 0, b0 = 0, w = 0, h = 0;
  bool inside(int a, int b) const { return a >= a0 && a < a0 + w && b >= b0 && b < b0 + h; }
};

// Bounding box of the points whose quantised phi differs from the far-field
// value `far` by more than `tol`. Decoding and encoding again gives the same
// box and values as long as the box does not reach the patch's outer ring
// (whose median is the far-field value).
Box level_set_box(const float* phi, int L, float s, double tol, float far) {
  int a0 = L, a1 = -1, b0 = L, b1 = -1;
  for (int b = 0; b < L; ++b)
    for (int a = 0; a < L; ++a)
      if (std::abs(double(quantise(phi[std::size_t(b) * L + a], s)) * s - double(far)) > tol) {
        a0 = std::min(a0, a);
        a1 = std::max(a1, a);
        b0 = std::min(b0, b);
        b1 = std::max(b1, b);
      }
  Box box;
  if (a1 >= 0) box = {a0, b0, a1 - a0 + 1, b1 - b0 + 1};
  return box;
}

// Mean of a patch outside the box (`fallback` when the box is the whole patch).
float outside_mean(const float* v, int L, const Box& box, float fallback) {
  double sum = 0;
  long n = 0;
  for (int b = 0; b < L; ++b)
    for (int a = 0; a < L; ++a)
      if (!box.inside(a, b)) {
        sum += v[std::size_t(b) * L + a];
        ++n;
      }
  return n > 0 ? float(sum / double(n)) : fallback;
}

constexpr hsize_t kRaggedChunk = 1 << 13;

const char* storage_name(LevelSetStorage s) { return s == LevelSetStorage::compact ? "compact" : "full"; }

}  // namespace

template <class T>
static double median_ring(const T* v, int w, int h) {
  if (w <= 1 && h <= 1) return w == 1 && h == 1 ? double(v[0]) : -1.0;
  std::vector<double> ring;
  ring.reserve(std::size_t(2 * (w + h)));
  for (int k = 0; k < w; ++k) {
    ring.push_back(v[k]);                           // bottom row
    ring.push_back(v[std::size_t(h - 1) * w + k]);  // top row
  }
  for (int k = 1; k < h - 1; ++k) {
    ring.push_back(v[std::size_t(k) * w]);          // left column
    ring.push_back(v[std::size_t(k) * w + w - 1]);  // right column
  }
  const auto mid = ring.begin() + ring.size() / 2;
  std::nth_element(ring.begin(), mid, ring.end());
  return *mid;
}
double far_field_value(const double* v, int L) { return median_ring(v, L, L); }
double far_field_value(const float* v, int L) { return median_ring(v, L, L); }
double far_field_value(const float* v, int w, int h) { return median_ring(v, w, h); }

namespace {
// The far-field value of array `name` of c (phi or a field, values v): the one
// it was read with, else the median of its patch's outer ring.
float far_value_of(const CellRecord& c, const std::string& name, const std::vector<float>& v, int L) {
  const auto it = c.far_value.find(name);
  return it != c.far_value.end() ? it->second : float(far_field_value(v.data(), L));
}
}  // namespace

CellRecord reembed_cell(const CellRecord& c, int L_new) {
  const int L = c.patch.w;
  if (c.patch.h != L || int(c.phi.size()) != L * L || (L_new - L) % 2 != 0 || L_new < 1)
    throw Error(fmt::format("internal: cannot re-embed a {}x{} patch in {}x{}", c.patch.w, c.patch.h, L_new, L_new),
                ExitCode::internal);
  const int d = (L_new - L) / 2;  // new point (a, b) is old point (a - d, b - d)
  auto embed = [&](const std::vector<float>& v, const std::string& name) {
    std::vector<float> out(std::size_t(L_new) * L_new, far_value_of(c, name, v, L));
    for (int b = 0; b < L_new; ++b)
      for (int a = 0; a < L_new; ++a) {
        const int sa = a - d, sb = b - d;
        if (sa >= 0 && sa < L && sb >= 0 && sb < L) out[std::size_t(b) * L_new + a] = v[std::size_t(sb) * L + sa];
      }
    return out;
  };
  CellRecord r = c;
  r.patch = {c.patch.ox - d, c.patch.oy - d, L_new, L_new};
  r.phi = embed(c.phi, "phi");
  for (auto& [name, v] : r.fields) v = embed(c.fields.at(name), name);
  return r;
}

// ---------------------------------------------------------------------------
// Room on disk for the next frame, reserved before any of it is written. A
// write that fails half-way leaves the file's recorded end beyond its real end,
// and libhdf5 then refuses to open it ("truncated file"), losing every frame;
// a reservation that fails leaves the file as it was, with every frame before
// readable. fallocate(FALLOC_FL_KEEP_SIZE) claims the blocks past the end of
// the file without changing its size; file systems without it (some network
// ones) go unprotected. The file-size limit (ulimit -f) is checked as well.
class SpaceReservation {
 public:
  void open(const std::string& path) {
    path_ = path;
    fd_ = ::open(path.c_str(), O_RDWR | O_CLOEXEC);
  }
  ~SpaceReservation() { release(); }
  // Throws RuntimeFailure naming the file and the reason.
  void reserve(std::uint64_t bytes, int frame) {
    if (fd_ < 0) return;
    struct stat st {};
    if (::fstat(fd_, &st) != 0) return;
    const std::uint64_t size = std::uint64_t(st.st_size);
    auto fail = [&](int err) {
      throw RuntimeFailure(
          fmt::format("{}: cannot write frame {}: {} (reserving {} bytes for it; the {} complete "
                      "frames stay readable)",
                      path_, frame, std::strerror(err), bytes, frame));
    };
    struct rlimit lim {};
    if (::getrlimit(RLIMIT_FSIZE, &lim) == 0 && lim.rlim_cur != RLIM_INFINITY && size + bytes > lim.rlim_cur)
      fail(EFBIG);
    if (size + bytes <= reserved_to_) return;
    if (::fallocate(fd_, FALLOC_FL_KEEP_SIZE, off_t(size), off_t(bytes)) != 0) {
      if (errno == EOPNOTSUPP || errno == ENOSYS) return;
      fail(errno);
    }
    reserved_to_ = size + bytes;
  }
  // Gives back the blocks reserved past the end of the file.
  void release() {
    if (fd_ < 0) return;
    struct stat st {};
    if (reserved_to_ > 0 && ::fstat(fd_, &st) == 0 && std::uint64_t(st.st_size) < reserved_to_)
      ::fallocate(fd_, FALLOC_FL_PUNCH_HOLE | FALLOC_FL_KEEP_SIZE, st.st_size, off_t(reserved_to_ - st.st_size));
    ::close(fd_);
    fd_ = -1;
  }

 private:
  std::string path_;
  int fd_ = -1;
  std::uint64_t reserved_to_ = 0;
};

struct TrajectoryWriter::Impl {
  std::string path;
  TrajectoryLayout layout;
  Handle file;
  Handle time, step, offset, phi, com, velocity, polarity, orientation;
  std::vector<Handle> energy, fields, scalars, solver;
  // Compact form: per cell box and first value; per patch array (phi, then the
  // fields) the int16 values, the quantum and the far-field value.
  Handle box, start;
  struct Ragged {
    Handle values, quantum, far;
  };
  std::vector<Ragged> ragged;
  hsize_t n_values = 0;  // where the next frame's values start
  int frames = 0;
  SpaceReservation space;
  std::uint64_t frame_bytes = 0;  // upper bound of one frame on disk
  // The frame being written (begin_frame .. end_frame): its header and the
  // small per-cell numbers, written whole by end_frame.
  bool in_frame = false, frame_failed = false;
  int cells_done = 0;
  double time_value = 0;
  long step_value = 0;
  std::vector<double> energy_values, solver_values;  // in layout order
  std::vector<int> off_v;
  std::vector<double> com_v, vel_v, pol_v, ori_v;
  std::vector<std::vector<double>> scalar_values;
  // Compact form: boxes, starts, quantum and far-field value of every cell;
  // the values from `written` to `at` not yet on disk (less than a chunk plus
  // one batch), per array.
  std::vector<int> boxes;
  std::vector<long long> starts;
  std::vector<std::vector<float>> quantum, far;
  std::vector<std::vector<std::int16_t>> pending;
  hsize_t at = 0, written = 0;
  void require_frame(const char* call) const;
  void write_cells(const std::vector<CellRecord>& cells);
  void compact_cells(const std::vector<CellRecord>& cells, int first, hsize_t k);
  void finish_frame();
};

TrajectoryWriter::TrajectoryWriter(const std::string& path, const TrajectoryLayout& layout, const Params& params)
    : impl_(std::make_unique<Impl>()) {
  h5::QuietErrors quiet;
  auto& m = *impl_;
  m.path = path;
  m.layout = layout;
  Handle fapl = make_fapl_latest();
  m.file = Handle(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, h5::untimed_file_plist(), fapl));
  if (!m.file.valid()) h5::write_failed(path, "cannot create trajectory file");
  h5::write_attr(m.file, "format", std::string(kTrajectoryFormatName));
  const bool compact = layout.level_sets == LevelSetStorage::compact;
  h5::write_attr(m.file, "format_version", long(compact ? 2 : 1));
  h5::write_attr(m.file, "producer", std::string("cellfield"));
  write_params(m.file, params);

  Handle grid(h5::check_write(H5Gcreate2(m.file, "grid", H5P_DEFAULT, h5::untimed_group_plist(), H5P_DEFAULT), m.file,
                              "cannot create group grid"));
  h5::write_attr(grid, "nx", long(layout.grid.nx));
  h5::write_attr(grid, "ny", long(layout.grid.ny));
  h5::write_attr(grid, "h", layout.grid.h);
  h5::write_attr(grid, "lx", layout.grid.lx());
  h5::write_attr(grid, "ly", layout.grid.ly());
  h5::write_attr(grid, "periodic", long(layout.grid.periodic));
  if (!layout.allowed.empty()) {
    h5::write_dataset(grid, "allowed", H5T_NATIVE_UCHAR, H5T_STD_U8LE,
                      {hsize_t(layout.grid.ny), hsize_t(layout.grid.nx)}, layout.allowed.data());
  }
  Handle cells(h5::check_write(H5Gcreate2(m.file, "cells", H5P_DEFAULT, h5::untimed_group_plist(), H5P_DEFAULT), m.file,
                               "cannot create group cells"));
  h5::write_attr(cells, "n_cells", long(layout.n_cells));
  h5::write_attr(cells, "patch_size", long(layout.patch_size));
  h5::write_attr(cells, "model", layout.model);
  std::string names;
  for (const auto& f : layout.cell_fields) names += (names.empty() ? "" : ",") + f;
  h5::write_attr(cells, "fields", names);
  std::string snames;
  for (const auto& f : layout.cell_scalars) snames += (snames.empty() ? "" : ",") + f;
  h5::write_attr(cells, "scalars", snames);
  h5::write_attr(cells, "level_sets", std::string(storage_name(layout.level_sets)));
  if (compact) {
    h5::write_attr(cells, "level_set_tolerance", layout.level_set_tolerance);
    h5::write_attr(cells, "level_set_quantum", double(kLevelSetQuantum));
  }

  Handle frames(h5::check_write(H5Gcreate2(m.file, "frames", H5P_DEFAULT, h5::untimed_group_plist(), H5P_DEFAULT),
                                m.file, "cannot create group frames"));
  const hsize_t n = layout.n_cells, L = layout.patch_size;
  const int z = layout.compression;
  m.time = h5::create_extendible(frames, "time", H5T_IEEE_F64LE, {}, {}, 0);
  m.step = h5::create_extendible(frames, "step", H5T_STD_I64LE, {}, {}, 0);
  m.offset = h5::create_extendible(frames, "offset", H5T_STD_I32LE, {n, 2}, {n, 2}, 0);
  // Chunks of 8192 values (16 kB of int16) for the ragged arrays; each frame
  // starts on a chunk (append_compact).
  if (compact) {
    m.box = h5::create_extendible(frames, "box", H5T_STD_I32LE, {n, 4}, {n, 4}, z);
    m.start = h5::create_extendible(frames, "start", H5T_STD_I64LE, {n}, {n}, z);
    Impl::Ragged r;
    r.values = h5::create_ragged(frames, "phi_values", H5T_STD_I16LE, kRaggedChunk, z);
    r.quantum = h5::create_extendible(frames, "phi_quantum", H5T_IEEE_F32LE, {n}, {n}, z);
    r.far = h5::create_extendible(frames, "phi_far", H5T_IEEE_F32LE, {n}, {n}, z);
    m.ragged.push_back(std::move(r));
  } else {
    m.phi = h5::create_extendible(frames, "phi", H5T_IEEE_F32LE, {n, L, L}, {1, L, L}, z);
  }
  m.com = h5::create_extendible(frames, "com", H5T_IEEE_F64LE, {n, 2}, {n, 2}, 0);
  m.velocity = h5::create_extendible(frames, "velocity", H5T_IEEE_F64LE, {n, 2}, {n, 2}, 0);
  m.polarity = h5::create_extendible(frames, "polarity", H5T_IEEE_F64LE, {n, 2}, {n, 2}, 0);
  m.orientation = h5::create_extendible(frames, "orientation", H5T_IEEE_F64LE, {n}, {n}, 0);
  Handle eg(h5::check_write(H5Gcreate2(frames, "energy", H5P_DEFAULT, h5::untimed_group_plist(), H5P_DEFAULT), frames,
                            "cannot create group energy"));
  for (const auto& e : layout.energy_terms) m.energy.push_back(h5::create_extendible(eg, e, H5T_IEEE_F64LE, {}, {}, 0));
  if (!layout.solver_stats.empty()) {
    Handle sg(H5Gcreate2(frames, "solver", H5P_DEFAULT, h5::untimed_group_plist(), H5P_DEFAULT));
    for (const auto& e : layout.solver_stats)
      m.solver.push_back(h5::create_extendible(sg, e, H5T_IEEE_F64LE, {}, {}, 0));
  }
  if (!layout.cell_fields.empty()) {
    Handle fg(h5::check_write(H5Gcreate2(frames, "fields", H5P_DEFAULT, h5::untimed_group_plist(), H5P_DEFAULT), frames,
                              "cannot create group fields"));
    for (const auto& f : layout.cell_fields) {
      if (compact) {
        Impl::Ragged r;
        r.values = h5::create_ragged(fg, f + "_values", H5T_STD_I16LE, kRaggedChunk, z);
        r.quantum = h5::create_extendible(fg, f + "_quantum", H5T_IEEE_F32LE, {n}, {n}, z);
        r.far = h5::create_extendible(fg, f + "_far", H5T_IEEE_F32LE, {n}, {n}, z);
        m.ragged.push_back(std::move(r));
      } else {
        m.fields.push_back(h5::create_extendible(fg, f, H5T_IEEE_F32LE, {n, L, L}, {1, L, L}, z));
      }
    }
  }
  if (!layout.cell_scalars.empty()) {
    Handle sg(h5::check_write(H5Gcreate2(frames, "scalars", H5P_DEFAULT, h5::untimed_group_plist(), H5P_DEFAULT),
                              frames, "cannot create group scalars"));
    for (const auto& f : layout.cell_scalars)
      m.scalars.push_back(h5::create_extendible(sg, f, H5T_IEEE_F64LE, {n}, {n}, 0));
  }
  // From here on only appends: readers may look at the file while it grows, and
  // a killed writer leaves every flushed frame readable.
  h5::check_write(H5Fstart_swmr_write(m.file), m.file, "cannot start SWMR writing");
  // One frame uncompressed (deflate may add 0.1 %), one chunk header per cell
  // and dataset, and room for the chunk indices and object headers.
  const std::uint64_t values = std::uint64_t(n) * L * L * (1 + layout.cell_fields.size());
  const std::uint64_t per_cell = 8 * (2 + 2 + 2 + 1 + layout.cell_scalars.size()) + 4 * 2;
  m.frame_bytes = values * 4 + values * 4 / 512 + n * (per_cell + 64 * (1 + layout.cell_fields.size())) +
                  8 * (2 + layout.energy_terms.size()) + (64u << 10);
  // Compact frames hold 2 bytes per stored value and 24 + 8 per array per
  // cell; append() reserves for the boxes of each frame.
  if (compact)
    m.frame_bytes =
        n * (per_cell + 24 + 8 * (1 + layout.cell_fields.size())) + 8 * (2 + layout.energy_terms.size()) + (128u << 10);
  m.space.open(path);
}

TrajectoryWriter::~TrajectoryWriter() {
  try {
    close();
  } catch (...) {
  }
}

void TrajectoryWriter::close() {
  h5::QuietErrors quiet;
  if (impl_ && impl_->file.valid()) {
    // Frames are flushed as they are appended; this flush only fails when the
    // last one did too (reported there), so it is not checked.
    H5Fflush(impl_->file, H5F_SCOPE_GLOBAL);
    impl_->energy.clear();
    impl_->solver.clear();
    impl_->fields.clear();
    impl_->scalars.clear();
    impl_->time.reset();
    impl_->step.reset();
    impl_->offset.reset();
    impl_->phi.reset();
    impl_->ragged.clear();
    impl_->box.reset();
    impl_->start.reset();
    impl_->com.reset();
    impl_->velocity.reset();
    impl_->polarity.reset();
    impl_->orientation.reset();
    impl_->file.reset();
    impl_->space.release();
  }
}

int TrajectoryWriter::n_frames() const { return impl_->frames; }

void TrajectoryWriter::append(const Frame& f) {
  begin_frame(f);
  append_cells(f.cells);
  end_frame();
}

void TrajectoryWriter::Impl::require_frame(const char* call) const {
  if (!file.valid())
    throw Error(fmt::format("internal: {}: {} on a closed trajectory writer", path, call), ExitCode::internal);
  if (!in_frame || frame_failed)
    throw Error(
        fmt::format("internal: {}: {} without begin_frame (or after a failed call) for frame {}", path, call, frames),
        ExitCode::internal);
}

void TrajectoryWriter::begin_frame(const Frame& f) {
  h5::QuietErrors quiet;
  auto& m = *impl_;
  const auto& lay = m.layout;
  if (!m.file.valid())
    throw Error(fmt::format("internal: {}: begin_frame on a closed trajectory writer", m.path), ExitCode::internal);
  if (m.in_frame && !m.frame_failed)
    throw Error(fmt::format("internal: {}: begin_frame while frame {} is not ended", m.path, m.frames),
                ExitCode::internal);
  const std::size_t n = std::size_t(lay.n_cells), nq = 1 + lay.cell_fields.size();
  m.in_frame = true;
  m.frame_failed = false;
  m.cells_done = 0;
  m.time_value = f.time;
  m.step_value = f.step;
  auto values_of = [](const std::vector<std::string>& names, const std::map<std::string, double>& given) {
    std::vector<double> v(names.size(), kNaN);
    for (std::size_t e = 0; e < names.size(); ++e)
      if (auto it = given.find(names[e]); it != given.end()) v[e] = it->second;
    return v;
  };
  m.energy_values = values_of(lay.energy_terms, f.energy);
  m.solver_values = values_of(lay.solver_stats, f.solver);
  m.off_v.assign(2 * n, 0);
  m.com_v.assign(2 * n, kNaN);
  m.vel_v.assign(2 * n, kNaN);
  m.pol_v.assign(2 * n, kNaN);
  m.ori_v.assign(n, kNaN);
  m.scalar_values.assign(lay.cell_scalars.size(), std::vector<double>(n, kNaN));
  const bool compact = lay.level_sets == LevelSetStorage::compact;
  if (compact) {
    m.boxes.assign(4 * n, 0);
    m.starts.assign(n, 0);
    m.quantum.assign(nq, std::vector<float>(n));
    m.far.assign(nq, std::vector<float>(n));
    m.pending.resize(nq);
    for (auto& p : m.pending) p.clear();
    m.at = m.written = m.n_values;
  }
  try {
    if (!compact) m.space.reserve(m.frame_bytes, m.frames);
  } catch (...) {
    m.frame_failed = true;
    throw;
  }
}

void TrajectoryWriter::append_cells(const std::vector<CellRecord>& cells) {
  h5::QuietErrors quiet;
  auto& m = *impl_;
  m.require_frame("append_cells");
  try {
    m.write_cells(cells);
  } catch (...) {
    m.frame_failed = true;
    throw;
  }
}

void TrajectoryWriter::end_frame() {
  h5::QuietErrors quiet;
  auto& m = *impl_;
  m.require_frame("end_frame");
  try {
    m.finish_frame();
  } catch (...) {
    m.frame_failed = true;
    throw;
  }
  m.in_frame = false;
  ++m.frames;
}

// Cells [cells_done, cells_done + cells.size()) of the current frame: their
// patches are written now (full: one chunk per cell and array; compact: every
// whole chunk of values), their small per-cell numbers kept for end_frame.
void TrajectoryWriter::Impl::write_cells(const std::vector<CellRecord>& cells) {
  const int n = layout.n_cells, L = layout.patch_size;
  const int first = cells_done;
  if (cells.size() > std::size_t(n - first))
    throw Error(fmt::format("internal: {}: frame {} gets {} cells, the trajectory has {}", path, frames,
                            std::size_t(first) + cells.size(), n),
                ExitCode::internal);
  const int count = int(cells.size());
  if (count == 0) return;
  for (int j = 0; j < count; ++j) {
    const auto& c = cells[j];
    const int i = first + j;
    if (c.patch.w != L || c.patch.h != L || int(c.phi.size()) != L * L)
      throw Error(fmt::format("internal: cell {} patch is not {}x{}", i, L, L), ExitCode::internal);
    for (const auto& name : layout.cell_fields) {
      auto it = c.fields.find(name);
      if (it == c.fields.end() || int(it->second.size()) != L * L)
        throw Error(fmt::format("internal: cell {} lacks field {}", i, name), ExitCode::internal);
    }
    off_v[2 * i] = c.patch.ox;
    off_v[2 * i + 1] = c.patch.oy;
    for (int d = 0; d < 2; ++d) {
      com_v[2 * i + d] = c.com[d];
      vel_v[2 * i + d] = c.velocity[d];
      pol_v[2 * i + d] = c.polarity[d];
    }
    ori_v[i] = c.orientation;
    for (std::size_t q = 0; q < layout.cell_scalars.size(); ++q) {
      auto it = c.scalars.find(layout.cell_scalars[q]);
      scalar_values[q][i] = it == c.scalars.end() ? kNaN : it->second;
    }
  }
  const hsize_t k = hsize_t(frames);
  if (layout.level_sets == LevelSetStorage::compact) {
    compact_cells(cells, first, k);
  } else {
    // One chunk (a patch) per cell and array, cell after cell: the file's
    // layout then follows the order of the cells alone, whatever the batches.
    for (int j = 0; j < count; ++j) {
      const hsize_t i = hsize_t(first + j);
      h5::write_item_part(phi, k, i, 1, H5T_NATIVE_FLOAT, cells[j].phi.data());
      for (std::size_t q = 0; q < layout.cell_fields.size(); ++q)
        h5::write_item_part(fields[q], k, i, 1, H5T_NATIVE_FLOAT, cells[j].fields.at(layout.cell_fields[q]).data());
    }
  }
  cells_done += count;
}

// Compact level sets: each cell's box where phi departs from its far-field
// value (the median of the patch's outer ring), and for phi and every
// field the int16 values of that box (rows of w values, cells one after the
// other), the quantum and the far-field value (docs/file-format.md). Values
// are written by whole chunks as they come (each chunk once: a rewritten
// compressed chunk would leave its old copy as dead space in the file), after
// the cell that completes them, so that the file's layout follows the order
// of the cells alone, whatever the batches; the last, partial chunk of the
// frame waits for end_frame.
void TrajectoryWriter::Impl::compact_cells(const std::vector<CellRecord>& cells, int first, hsize_t k) {
  const int L = layout.patch_size;
  const std::size_t nq = 1 + layout.cell_fields.size();
  auto check_finite = [&](const std::vector<float>& v, int i, const std::string& what) {
    for (float x : v)
      if (!std::isfinite(x))
        throw Error(fmt::format("internal: cell {} has a non-finite {} (frame {})", i, what, k), ExitCode::internal);
  };
  for (std::size_t j = 0; j < cells.size(); ++j) {
    const auto& c = cells[j];
    const int i = first + int(j);
    check_finite(c.phi, i, "phi");
    for (const auto& name : layout.cell_fields) check_finite(c.fields.at(name), i, "field " + name);
  }
  std::vector<hsize_t> ends;  // where the values of each cell of the batch end
  ends.reserve(cells.size());
  for (std::size_t j = 0; j < cells.size(); ++j) {
    const auto& c = cells[j];
    const int i = first + int(j);
    const float s = patch_quantum(c.phi.data(), c.phi.size());
    // The far-field value: first the median of the patch's outer ring, then
    // the mean of phi outside the box found with it (which keeps the patch's
    // sum of phi, hence the analysis's area moment), and the box again with
    // that value. Decoding gives the ring that value, so encoding again finds
    // the same value and box (unless the box reaches the ring).
    const bool read_back = c.far_value.count("phi") > 0;
    const float far0 = far_value_of(c, "phi", c.phi, L);
    const Box b0 = level_set_box(c.phi.data(), L, s, layout.level_set_tolerance, far0);
    // (A frame read back keeps its value: its points outside the box hold it.)
    const float phi_far = read_back ? far0 : outside_mean(c.phi.data(), L, b0, far0);
    const Box bb = level_set_box(c.phi.data(), L, s, layout.level_set_tolerance, phi_far);
    boxes[4 * i] = bb.a0;
    boxes[4 * i + 1] = bb.b0;
    boxes[4 * i + 2] = bb.w;
    boxes[4 * i + 3] = bb.h;
    starts[i] = (long long)at;
    for (std::size_t q = 0; q < nq; ++q) {
      const std::vector<float>& v = q == 0 ? c.phi : c.fields.at(layout.cell_fields[q - 1]);
      const float sq = q == 0 ? s : patch_quantum(v.data(), v.size());
      quantum[q][i] = sq;
      far[q][i] = q == 0 ? phi_far : far_value_of(c, layout.cell_fields[q - 1], v, L);
      for (int b = bb.b0; b < bb.b0 + bb.h; ++b)
        for (int a = bb.a0; a < bb.a0 + bb.w; ++a) pending[q].push_back(quantise(v[std::size_t(b) * L + a], sq));
    }
    at += hsize_t(bb.w) * hsize_t(bb.h);
    ends.push_back(at);
  }
  // Room for the values not yet on disk and the rest of the frame (the small
  // per-cell arrays, written by end_frame), before any of this batch is written.
  const hsize_t pend = at - written;
  space.reserve(frame_bytes + 2 * nq * (pend + kRaggedChunk) + 2 * nq * pend / 512, int(k));
  const hsize_t base = written;  // where pending[q][0] sits
  for (hsize_t end : ends) {
    const hsize_t upto = end / kRaggedChunk * kRaggedChunk;  // the frame starts on a chunk
    if (upto <= written) continue;
    for (std::size_t q = 0; q < nq; ++q)
      h5::write_range(ragged[q].values, written, upto - written, H5T_NATIVE_SHORT,
                      pending[q].data() + (written - base));
    written = upto;
  }
  for (auto& p : pending) p.erase(p.begin(), p.begin() + std::ptrdiff_t(written - base));
}

// The rest of the frame: the last values (compact), the per-cell numbers, the
// energies, and last the time axis that marks the frame complete.
void TrajectoryWriter::Impl::finish_frame() {
  const auto& lay = layout;
  const hsize_t k = hsize_t(frames);
  if (cells_done != lay.n_cells)
    throw Error(fmt::format("internal: {}: frame {} ended with {} of its {} cells", path, k, cells_done, lay.n_cells),
                ExitCode::internal);
  const bool compact = lay.level_sets == LevelSetStorage::compact;
  if (compact) {
    for (std::size_t q = 0; q < ragged.size(); ++q) {
      h5::write_range(ragged[q].values, written, at - written, H5T_NATIVE_SHORT, pending[q].data());
      h5::write_item(ragged[q].quantum, k, H5T_NATIVE_FLOAT, quantum[q].data());
      h5::write_item(ragged[q].far, k, H5T_NATIVE_FLOAT, far[q].data());
    }
    h5::write_item(box, k, H5T_NATIVE_INT, boxes.data());
    h5::write_item(start, k, H5T_NATIVE_LLONG, starts.data());
  }
  h5::write_item(offset, k, H5T_NATIVE_INT, off_v.data());
  h5::write_item(com, k, H5T_NATIVE_DOUBLE, com_v.data());
  h5::write_item(velocity, k, H5T_NATIVE_DOUBLE, vel_v.data());
  h5::write_item(polarity, k, H5T_NATIVE_DOUBLE, pol_v.data());
  h5::write_item(orientation, k, H5T_NATIVE_DOUBLE, ori_v.data());
  for (std::size_t e = 0; e < energy.size(); ++e) h5::write_item(energy[e], k, H5T_NATIVE_DOUBLE, &energy_values[e]);
  for (std::size_t e = 0; e < solver.size(); ++e) h5::write_item(solver[e], k, H5T_NATIVE_DOUBLE, &solver_values[e]);
  for (std::size_t q = 0; q < scalars.size(); ++q)
    h5::write_item(scalars[q], k, H5T_NATIVE_DOUBLE, scalar_values[q].data());
  // Data first, flushed; then the time axis that marks the frame complete.
  h5::check_write(H5Fflush(file, H5F_SCOPE_GLOBAL), file, fmt::format("cannot write frame {}", k));
  const long long st = step_value;
  h5::write_item(step, k, H5T_NATIVE_LLONG, &st);
  h5::write_item(time, k, H5T_NATIVE_DOUBLE, &time_value);
  h5::check_write(H5Fflush(file, H5F_SCOPE_GLOBAL), file, fmt::format("cannot write frame {}", k));
  // The next frame starts on a fresh chunk: a chunk written once is never
  // rewritten. The gap holds the fill value 0, which deflate removes.
  if (compact) n_values = (at + kRaggedChunk - 1) / kRaggedChunk * kRaggedChunk;
}

// ---------------------------------------------------------------------------
struct TrajectoryReader::Impl {
  std::string path;
  Handle file;
  TrajectoryLayout layout;
  std::string toml;
  std::map<std::string, double> parameters;  // numeric entries of `toml`
  int version = 0;
  int frames = 0;
  Handle time, step, offset, phi, com, velocity, polarity, orientation;
  std::vector<Handle> energy, fields, scalars, solver;
  Handle box, start;                         // compact form
  std::vector<Handle> values, quantum, far;  // compact: phi, then the fields
  // Decodes the compact patches of frame k into phi and the fields.
  void read_compact(int k, const std::string& what, Frame& f) const;
};

namespace {
Handle open_ro(const std::string& path) {
  // SWMR read also opens a file whose writer was killed (its status flags still set).
  // A SWMR reader retries metadata whose checksum fails (the writer may be
  // half-way through an update), by default 100 times with growing sleeps: a
  // damaged file then hangs the open for minutes (found by fuzz_trajectory).
  // A few attempts cover a concurrent writer's flush.
  Handle fapl(H5Pcreate(H5P_FILE_ACCESS));
  H5Pset_metadata_read_attempts(fapl, 8);
  Handle f(H5Fopen(path.c_str(), H5F_ACC_RDONLY | H5F_ACC_SWMR_READ, fapl));
  if (!f.valid()) f = Handle(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT));
  return f;
}
// Opens a per-frame dataset and checks that each item (one frame) has the shape
// `item`: reads copy one item into a buffer of exactly that size, so a foreign
// or damaged file with other dimensions must be refused here.
Handle open_dset(hid_t loc, const std::string& name, const std::string& path, const std::vector<hsize_t>& item) {
  if (!h5::has_link(loc, name))
    throw InputError(fmt::format("{}: not a complete cellfield trajectory (missing {})", path, name));
  Handle d(h5::check(H5Dopen2(loc, name.c_str(), H5P_DEFAULT), path + ": cannot open " + name));
  const auto dd = h5::dims(d);
  bool ok = dd.size() == item.size() + 1;
  for (std::size_t i = 0; ok && i < item.size(); ++i) ok = dd[i + 1] == item[i];
  if (!ok) {
    std::string want = "frames";
    for (auto x : item) want += fmt::format(" x {}", x);
    std::string got;
    for (auto x : dd) got += fmt::format("{}{}", got.empty() ? "" : " x ", x);
    throw InputError(fmt::format("{}: /frames/{} has shape ({}), expected ({})", path, name, got, want));
  }
  return d;
}
// The scalar series of /frames/GROUP (energy terms, solver statistics), if the
// group is there: every dataset in it is one, named by its name.
void open_series(hid_t frames, const char* group, const std::string& path, std::vector<std::string>& names,
                 std::vector<Handle>& dsets) {
  if (!h5::has_link(frames, group)) return;
  Handle g(H5Gopen2(frames, group, H5P_DEFAULT));
  std::vector<std::string> found;
  H5Literate(g, H5_INDEX_NAME, H5_ITER_INC, nullptr, collect_names, &found);
  for (const auto& name : found) {
    names.push_back(name);
    dsets.push_back(open_dset(g, name, path, {}));
  }
}
// Item k of each series into out[name]; NaN where a series is shorter.
void read_series(const std::vector<std::string>& names, const std::vector<Handle>& dsets, int k,
                 const std::string& what, std::map<std::string, double>& out) {
  for (std::size_t e = 0; e < names.size(); ++e) {
    double v = kNaN;
    if (h5::dims(dsets[e])[0] > hsize_t(k)) h5::read_item(dsets[e], k, H5T_NATIVE_DOUBLE, &v, what);
    out[names[e]] = v;
  }
}
// Largest frame the reader accepts: n_cells * patch_size^2 values of phi. A
// damaged header could otherwise ask for terabytes (2^28 floats = 1 GiB, i.e.
// 10000 cells of 160^2 points).
constexpr double kMaxPatchValues = double(1 << 28);
}  // namespace

bool is_cellfield_trajectory(const std::string& path) {
  h5::QuietErrors quiet;
  if (!std::filesystem::is_regular_file(path)) return false;
  if (H5Fis_hdf5(path.c_str()) <= 0) return false;
  Handle f = open_ro(path);
  if (!f.valid() || !h5::has_attr(f, "format")) return false;
  try {
    return h5::read_attr_string(f, "format", path) == kTrajectoryFormatName;
  } catch (const std::exception&) {
    return false;
  }
}

TrajectoryReader::TrajectoryReader(const std::string& path) : impl_(std::make_unique<Impl>()) {
  h5::QuietErrors quiet;
  auto& m = *impl_;
  m.path = path;
  if (!std::filesystem::exists(path)) throw InputError(fmt::format("{}: no such file", path));
  if (H5Fis_hdf5(path.c_str()) <= 0) throw InputError(fmt::format("{}: not an HDF5 file (or truncated)", path));
  m.file = open_ro(path);
  if (!m.file.valid()) throw InputError(fmt::format("{}: cannot open HDF5 file (damaged or truncated?)", path));
  if (!h5::has_attr(m.file, "format") || h5::read_attr_string(m.file, "format", path) != kTrajectoryFormatName)
    throw InputError(
        fmt::format("{}: HDF5 file is not a cellfield trajectory (no format = \"{}\")", path, kTrajectoryFormatName));
  m.version = int(h5::read_attr_long(m.file, "format_version", path));
  if (m.version > kTrajectoryFormatVersion)
    throw InputError(
        fmt::format("{}: trajectory format version {} is newer than this cellfield supports ({}); upgrade cellfield",
                    path, m.version, kTrajectoryFormatVersion));
  if (m.version < 1) throw InputError(fmt::format("{}: invalid trajectory format version {}", path, m.version));
  Handle params(h5::check(H5Gopen2(m.file, "parameters", H5P_DEFAULT), path + ": missing /parameters"));
  m.toml = h5::read_attr_string(params, "toml", path);
  try {
    m.parameters = numeric_entries(m.toml, path + ": /parameters");
  } catch (const InputError&) {
    throw;
  } catch (const Error& e) {
    throw InputError(e.what());
  }
  Handle grid(h5::check(H5Gopen2(m.file, "grid", H5P_DEFAULT), path + ": missing /grid"));
  auto& lay = m.layout;
  lay.grid.nx = int(h5::read_attr_long(grid, "nx", path));
  lay.grid.ny = int(h5::read_attr_long(grid, "ny", path));
  lay.grid.h = h5::read_attr_double(grid, "h", path);
  lay.grid.periodic = h5::read_attr_long(grid, "periodic", path) != 0;
  if (lay.grid.nx <= 0 || lay.grid.ny <= 0 || !(lay.grid.h > 0))
    throw InputError(fmt::format("{}: invalid grid {}x{} h={}", path, lay.grid.nx, lay.grid.ny, lay.grid.h));
  if (h5::has_link(grid, "allowed")) {
    Handle a(h5::check(H5Dopen2(grid, "allowed", H5P_DEFAULT), path + ": cannot open /grid/allowed"));
    const auto ad = h5::dims(a);
    if (ad.size() != 2 || ad[0] != hsize_t(lay.grid.ny) || ad[1] != hsize_t(lay.grid.nx))
      throw InputError(fmt::format("{}: /grid/allowed is not {} x {}", path, lay.grid.ny, lay.grid.nx));
    lay.allowed.resize(lay.grid.size());
    h5::read_dataset(grid, "allowed", H5T_NATIVE_UCHAR, lay.allowed.size(), lay.allowed.data(), path);
  }
  Handle cells(h5::check(H5Gopen2(m.file, "cells", H5P_DEFAULT), path + ": missing /cells"));
  lay.n_cells = int(h5::read_attr_long(cells, "n_cells", path));
  lay.patch_size = int(h5::read_attr_long(cells, "patch_size", path));
  lay.model = h5::read_attr_string(cells, "model", path);
  auto split = [](const std::string& names) {
    std::vector<std::string> out;
    for (std::size_t p = 0; p < names.size();) {
      auto q = names.find(',', p);
      if (q == std::string::npos) q = names.size();
      if (q > p) out.push_back(names.substr(p, q - p));
      p = q + 1;
    }
    return out;
  };
  lay.cell_fields = split(h5::read_attr_string(cells, "fields", path));
  if (h5::has_attr(cells, "scalars")) lay.cell_scalars = split(h5::read_attr_string(cells, "scalars", path));
  Handle frames(h5::check(H5Gopen2(m.file, "frames", H5P_DEFAULT), path + ": missing /frames"));
  if (lay.n_cells < 1 || lay.patch_size < 1 || double(lay.n_cells) * lay.patch_size * lay.patch_size > kMaxPatchValues)
    throw InputError(
        fmt::format("{}: invalid /cells: n_cells = {}, patch_size = {}", path, lay.n_cells, lay.patch_size));
  const hsize_t n = hsize_t(lay.n_cells), L = hsize_t(lay.patch_size);
  m.time = open_dset(frames, "time", path, {});
  m.step = open_dset(frames, "step", path, {});
  m.offset = open_dset(frames, "offset", path, {n, 2});
  const std::string storage =
      h5::has_attr(cells, "level_sets") ? h5::read_attr_string(cells, "level_sets", path) : "full";
  if (storage != "full" && storage != "compact")
    throw InputError(
        fmt::format("{}: /cells attribute level_sets = \"{}\" (expected \"full\" or \"compact\")", path, storage));
  lay.level_sets = storage == "compact" ? LevelSetStorage::compact : LevelSetStorage::full;
  if (lay.level_sets == LevelSetStorage::compact) {
    if (m.version < 2)
      throw InputError(fmt::format("{}: compact level sets in a version {} file (damaged file?)", path, m.version));
    lay.level_set_tolerance = h5::read_attr_double(cells, "level_set_tolerance", path);
    m.box = open_dset(frames, "box", path, {n, 4});
    m.start = open_dset(frames, "start", path, {n});
    std::vector<std::string> names{"phi"};
    for (const auto& f : lay.cell_fields) names.push_back("fields/" + f);
    for (const auto& name : names) {
      const std::string vname = name + "_values";
      if (!h5::has_link(frames, vname))
        throw InputError(fmt::format("{}: not a complete cellfield trajectory (missing {})", path, vname));
      m.values.emplace_back(h5::check(H5Dopen2(frames, vname.c_str(), H5P_DEFAULT), path + ": cannot open " + vname));
      if (h5::dims(m.values.back()).size() != 1)
        throw InputError(fmt::format("{}: /frames/{} is not one-dimensional", path, vname));
      m.quantum.push_back(open_dset(frames, name + "_quantum", path, {n}));
      m.far.push_back(open_dset(frames, name + "_far", path, {n}));
    }
  } else {
    m.phi = open_dset(frames, "phi", path, {n, L, L});
  }
  m.com = open_dset(frames, "com", path, {n, 2});
  m.velocity = open_dset(frames, "velocity", path, {n, 2});
  m.polarity = open_dset(frames, "polarity", path, {n, 2});
  m.orientation = open_dset(frames, "orientation", path, {n});
  // Every energy dataset present is an energy term.
  open_series(frames, "energy", path, lay.energy_terms, m.energy);
  open_series(frames, "solver", path, lay.solver_stats, m.solver);
  if (lay.level_sets == LevelSetStorage::full)
    for (const auto& f : lay.cell_fields) m.fields.push_back(open_dset(frames, "fields/" + f, path, {n, L, L}));
  for (const auto& f : lay.cell_scalars) m.scalars.push_back(open_dset(frames, "scalars/" + f, path, {n}));
  // A frame is complete once its time is written (the writer writes time last).
  m.frames = int(h5::dims(m.time)[0]);
  const Handle& patches = lay.level_sets == LevelSetStorage::compact ? m.box : m.phi;
  for (const Handle* d : std::initializer_list<const Handle*>{&m.step, &m.offset, &patches, &m.com}) {
    m.frames = std::min<int>(m.frames, int(h5::dims(*d)[0]));
  }
}

TrajectoryReader::~TrajectoryReader() = default;
int TrajectoryReader::n_frames() const { return impl_->frames; }
const TrajectoryLayout& TrajectoryReader::layout() const { return impl_->layout; }
const std::string& TrajectoryReader::params_toml() const { return impl_->toml; }
int TrajectoryReader::format_version() const { return impl_->version; }
std::string TrajectoryReader::description() const {
  return fmt::format("{} (cellfield trajectory v{}, {} frames, {} cells)", impl_->path, impl_->version, impl_->frames,
                     impl_->layout.n_cells);
}

Frame TrajectoryReader::read(int k) const {
  h5::QuietErrors quiet;
  const auto& m = *impl_;
  const auto& lay = m.layout;
  if (k < 0 || k >= m.frames)
    throw InputError(fmt::format("{}: frame {} out of range (the file has {} complete frames)", m.path, k, m.frames));
  const std::string what = fmt::format("{}: frame {}", m.path, k);
  const int n = lay.n_cells, L = lay.patch_size;
  Frame f;
  f.grid = lay.grid;
  f.index = k;
  f.source = m.path;
  f.allowed = lay.allowed;
  f.parameters = m.parameters;
  long long st = 0;
  h5::read_item(m.time, k, H5T_NATIVE_DOUBLE, &f.time, what);
  h5::read_item(m.step, k, H5T_NATIVE_LLONG, &st, what);
  f.step = long(st);
  std::vector<int> off(2 * n);
  std::vector<double> com(2 * n), vel(2 * n), pol(2 * n), ori(n);
  const bool compact = lay.level_sets == LevelSetStorage::compact;
  std::vector<float> phi(compact ? 0 : std::size_t(n) * L * L);
  h5::read_item(m.offset, k, H5T_NATIVE_INT, off.data(), what);
  if (!compact) h5::read_item(m.phi, k, H5T_NATIVE_FLOAT, phi.data(), what);
  h5::read_item(m.com, k, H5T_NATIVE_DOUBLE, com.data(), what);
  h5::read_item(m.velocity, k, H5T_NATIVE_DOUBLE, vel.data(), what);
  h5::read_item(m.polarity, k, H5T_NATIVE_DOUBLE, pol.data(), what);
  h5::read_item(m.orientation, k, H5T_NATIVE_DOUBLE, ori.data(), what);
  f.cells.resize(n);
  for (int i = 0; i < n; ++i) {
    auto& c = f.cells[i];
    c.label = i;
    c.patch = {off[2 * i], off[2 * i + 1], L, L};
    if (!compact) c.phi.assign(phi.begin() + std::size_t(i) * L * L, phi.begin() + std::size_t(i + 1) * L * L);
    c.com = {com[2 * i], com[2 * i + 1]};
    c.velocity = {vel[2 * i], vel[2 * i + 1]};
    c.polarity = {pol[2 * i], pol[2 * i + 1]};
    c.orientation = ori[i];
  }
  // A non-finite phase field is a damaged file (the solver stops before writing
  // one): refuse it here so that no analysis or export computes with it.
  auto check_finite = [&](const std::vector<float>& v, const std::string& field) {
    for (std::size_t j = 0; j < v.size(); ++j)
      if (!std::isfinite(v[j]))
        throw InputError(fmt::format("{}: cell {} has a non-finite {} ({} at patch point {})", what,
                                     j / (std::size_t(L) * L), field, v[j], j % (std::size_t(L) * L)));
  };
  if (compact) {
    m.read_compact(k, what, f);
  } else {
    check_finite(phi, "phi");
  }
  read_series(lay.energy_terms, m.energy, k, what, f.energy);
  read_series(lay.solver_stats, m.solver, k, what, f.solver);
  for (std::size_t q = 0; !compact && q < lay.cell_fields.size(); ++q) {
    h5::read_item(m.fields[q], k, H5T_NATIVE_FLOAT, phi.data(), what);
    check_finite(phi, "field " + lay.cell_fields[q]);
    for (int i = 0; i < n; ++i)
      f.cells[i].fields[lay.cell_fields[q]].assign(phi.begin() + std::size_t(i) * L * L,
                                                   phi.begin() + std::size_t(i + 1) * L * L);
  }
  for (std::size_t q = 0; q < lay.cell_scalars.size(); ++q) {
    std::vector<double> v(n);
    h5::read_item(m.scalars[q], k, H5T_NATIVE_DOUBLE, v.data(), what);
    for (int i = 0; i < n; ++i) f.cells[i].scalars[lay.cell_scalars[q]] = v[i];
  }
  return f;
}

void TrajectoryReader::Impl::read_compact(int k, const std::string& what, Frame& f) const {
  const int n = layout.n_cells, L = layout.patch_size;
  std::vector<int> boxes(4 * std::size_t(n));
  std::vector<long long> starts(n);
  h5::read_item(box, k, H5T_NATIVE_INT, boxes.data(), what);
  h5::read_item(start, k, H5T_NATIVE_LLONG, starts.data(), what);
  // The boxes must lie in their patches and their values in one run of at most
  // n L^2 values (a damaged file must not make the reader allocate more).
  long long lo = 0, hi = 0;
  for (int i = 0; i < n; ++i) {
    const int a0 = boxes[4 * i], b0 = boxes[4 * i + 1], w = boxes[4 * i + 2], h = boxes[4 * i + 3];
    if (a0 < 0 || b0 < 0 || w < 0 || h < 0 || a0 > L - w || b0 > L - h || starts[i] < 0)
      throw InputError(
          fmt::format("{}: cell {} has an invalid level-set box ({}, {}, {}, {}) or start {} in its {}x{} "
                      "patch (damaged file?)",
                      what, i, a0, b0, w, h, starts[i], L, L));
    const long long end = starts[i] + (long long)w * h;
    lo = i == 0 ? starts[i] : std::min(lo, starts[i]);
    hi = i == 0 ? end : std::max(hi, end);
  }
  if (double(hi - lo) > double(n) * L * L)
    throw InputError(
        fmt::format("{}: level-set values spread over {} values, more than {} cells of {}x{} (damaged file?)", what,
                    hi - lo, n, L, L));
  std::vector<std::int16_t> q(std::size_t(hi - lo));
  std::vector<float> qs(n), fs(n);
  for (std::size_t a = 0; a < values.size(); ++a) {
    const std::string field = a == 0 ? "phi" : "field " + layout.cell_fields[a - 1];
    h5::read_range(values[a], hsize_t(lo), hsize_t(hi - lo), H5T_NATIVE_SHORT, q.data(), what + " " + field);
    h5::read_item(quantum[a], k, H5T_NATIVE_FLOAT, qs.data(), what);
    h5::read_item(far[a], k, H5T_NATIVE_FLOAT, fs.data(), what);
    for (int i = 0; i < n; ++i) {
      if (!(qs[i] > 0) || !std::isfinite(qs[i]) || !std::isfinite(fs[i]))
        throw InputError(fmt::format("{}: cell {} has an invalid {} quantum {} or far-field value {} (damaged file?)",
                                     what, i, field, qs[i], fs[i]));
      std::vector<float>& out = a == 0 ? f.cells[i].phi : f.cells[i].fields[layout.cell_fields[a - 1]];
      out.assign(std::size_t(L) * L, fs[i]);
      f.cells[i].far_value[a == 0 ? "phi" : layout.cell_fields[a - 1]] = fs[i];
      const int a0 = boxes[4 * i], b0 = boxes[4 * i + 1], w = boxes[4 * i + 2], h = boxes[4 * i + 3];
      const std::int16_t* src = q.data() + (starts[i] - lo);
      for (int b = 0; b < h; ++b)
        for (int x = 0; x < w; ++x) {
          const float v = float(src[std::size_t(b) * w + x]) * qs[i];
          if (!std::isfinite(v))
            throw InputError(fmt::format("{}: cell {} has a non-finite {} (damaged file?)", what, i, field));
          out[std::size_t(b0 + b) * L + a0 + x] = v;
        }
    }
  }
}

std::unique_ptr<FrameSource> open_trajectory_source(const std::string& path) {
  return std::make_unique<TrajectoryReader>(path);
}

// ---------------------------------------------------------------------------
// Checkpoints. CheckpointWriter creates every dataset in name order (those of
// /reals, then those of /ints), each written whole at once or, when written in
// pieces, given its room in the file at once by writing its first value:
// HDF5 places a contiguous dataset when it is first written, so the file is
// laid out exactly as when every array comes whole (write_checkpoint).
struct CheckpointWriter::Impl {
  std::string path, tmp;
  int n_cells = 0, cells = 0;
  std::map<std::string, std::size_t> per_reals, per_ints;
  Handle file, reals_group, ints_group;
  std::map<std::string, Handle> real_sets, int_sets;  // the arrays written in pieces
  bool finished = false;                              // committed, or failed and removed
  void close() {
    real_sets.clear();
    int_sets.clear();
    ints_group.reset();
    reals_group.reset();
    file.reset();
  }
  // No half-written checkpoint stays behind; the previous one is untouched.
  // The message names the checkpoint, not the temporary that is now gone.
  [[noreturn]] void fail(const Error& e) {
    close();
    std::remove(tmp.c_str());
    finished = true;
    std::string msg = e.what();
    if (const auto p = msg.find(tmp); p != std::string::npos) msg.replace(p, tmp.size(), path);
    throw Error(msg, e.code());
  }
};

namespace {
// Creates /name and its datasets in name order: `whole` written now, `per`
// (values per cell) of n_cells cells allocated by writing their first value.
template <class T>
void create_checkpoint_group(hid_t file, const char* name, hid_t memtype, hid_t filetype,
                             const std::map<std::string, std::vector<T>>& whole,
                             const std::map<std::string, std::size_t>& per, int n_cells, Handle& group,
                             std::map<std::string, Handle>& sets) {
  group = Handle(h5::check_write(H5Gcreate2(file, name, H5P_DEFAULT, h5::untimed_group_plist(), H5P_DEFAULT), file,
                                 fmt::format("cannot create /{}", name)));
  std::map<std::string, bool> keys;  // name -> written whole
  for (const auto& kv : whole) keys[kv.first] = true;
  for (const auto& kv : per) keys[kv.first] = false;
  for (const auto& [k, is_whole] : keys) {
    if (is_whole) {
      const auto& v = whole.at(k);
      h5::write_dataset(group, k, memtype, filetype, {hsize_t(v.size())}, v.data());
      continue;
    }
    const hsize_t n = hsize_t(n_cells) * hsize_t(per.at(k));
    Handle space(H5Screate_simple(1, &n, nullptr));
    Handle d(h5::check_write(
        H5Dcreate2(group, k.c_str(), filetype, space, H5P_DEFAULT, h5::untimed_dataset_plist(), H5P_DEFAULT), group,
        "cannot create dataset " + k));
    const T zero{};  // overwritten by append_cells
    h5::write_part(d, k, 0, n > 0 ? 1 : 0, memtype, &zero);
    sets.emplace(k, std::move(d));
  }
}

template <class T>
void write_checkpoint_cells(const std::string& path, const char* group, int first, int count,
                            const std::map<std::string, std::size_t>& per,
                            const std::map<std::string, std::vector<T>>& given, std::map<std::string, Handle>& sets,
                            hid_t memtype) {
  for (const auto& kv : given)
    if (!per.count(kv.first))
      throw Error(fmt::format("internal: {}: '{}/{}' is not a per-cell checkpoint array", path, group, kv.first),
                  ExitCode::internal);
  for (const auto& [k, m] : per) {
    auto it = given.find(k);
    if (it == given.end() || it->second.size() != std::size_t(count) * m)
      throw Error(
          fmt::format("internal: {}: cells [{}, {}) of '{}/{}' need {} values, got {}", path, first, first + count,
                      group, k, std::size_t(count) * m, it == given.end() ? std::size_t(0) : it->second.size()),
          ExitCode::internal);
  }
  for (const auto& [k, m] : per)
    h5::write_part(sets.at(k), k, hsize_t(first) * m, hsize_t(count) * m, memtype, given.at(k).data());
}
}  // namespace

CheckpointWriter::CheckpointWriter(const std::string& path, const Checkpoint& cp, int n_cells,
                                   const std::map<std::string, std::size_t>& per_cell_reals,
                                   const std::map<std::string, std::size_t>& per_cell_ints)
    : impl_(std::make_unique<Impl>()) {
  h5::QuietErrors quiet;
  auto& m = *impl_;
  m.path = path;
  m.tmp = path + ".tmp";
  m.n_cells = n_cells;
  m.per_reals = per_cell_reals;
  m.per_ints = per_cell_ints;
  if (n_cells < 0) throw Error(fmt::format("internal: {}: checkpoint of {} cells", path, n_cells), ExitCode::internal);
  for (const auto& kv : per_cell_reals)
    if (cp.reals.count(kv.first))
      throw Error(fmt::format("internal: {}: 'reals/{}' both whole and per cell", path, kv.first), ExitCode::internal);
  for (const auto& kv : per_cell_ints)
    if (cp.ints.count(kv.first))
      throw Error(fmt::format("internal: {}: 'ints/{}' both whole and per cell", path, kv.first), ExitCode::internal);
  try {
    m.file = Handle(H5Fcreate(m.tmp.c_str(), H5F_ACC_TRUNC, h5::untimed_file_plist(), H5P_DEFAULT));
    if (!m.file.valid()) h5::write_failed(m.tmp, "cannot create checkpoint");
    h5::write_attr(m.file, "format", std::string("cellfield-checkpoint"));
    h5::write_attr(m.file, "format_version", long(kCheckpointFormatVersion));
    h5::write_attr(m.file, "step", cp.step);
    h5::write_attr(m.file, "time", cp.time);
    h5::write_attr(m.file, "n_frames", cp.n_frames);
    h5::write_attr(m.file, "toml", cp.params_toml);
    create_checkpoint_group(m.file, "reals", H5T_NATIVE_DOUBLE, H5T_IEEE_F64LE, cp.reals, per_cell_reals, n_cells,
                            m.reals_group, m.real_sets);
    create_checkpoint_group(m.file, "ints", H5T_NATIVE_LLONG, H5T_STD_I64LE, cp.ints, per_cell_ints, n_cells,
                            m.ints_group, m.int_sets);
  } catch (const Error& e) {
    m.fail(e);
  }
}

CheckpointWriter::~CheckpointWriter() {
  if (impl_ && !impl_->finished) {
    h5::QuietErrors quiet;
    impl_->close();
    std::remove(impl_->tmp.c_str());
  }
}

void CheckpointWriter::append_cells(int first, int count, const std::map<std::string, std::vector<double>>& reals,
                                    const std::map<std::string, std::vector<long long>>& ints) {
  h5::QuietErrors quiet;
  auto& m = *impl_;
  if (m.finished)
    throw Error(fmt::format("internal: {}: append_cells after commit or a failure", m.path), ExitCode::internal);
  if (first != m.cells || count < 0 || count > m.n_cells - first)
    throw Error(fmt::format("internal: {}: checkpoint cells [{}, {}) given after {} of {} cells", m.path, first,
                            first + count, m.cells, m.n_cells),
                ExitCode::internal);
  try {
    write_checkpoint_cells(m.path, "reals", first, count, m.per_reals, reals, m.real_sets, H5T_NATIVE_DOUBLE);
    write_checkpoint_cells(m.path, "ints", first, count, m.per_ints, ints, m.int_sets, H5T_NATIVE_LLONG);
  } catch (const Error& e) {
    if (e.code() == ExitCode::internal) throw;  // a caller's mistake: nothing written, the writer stays usable
    m.fail(e);
  }
  m.cells += count;
}

void CheckpointWriter::commit() {
  h5::QuietErrors quiet;
  auto& m = *impl_;
  if (m.finished)
    throw Error(fmt::format("internal: {}: commit after commit or a failure", m.path), ExitCode::internal);
  if (m.cells != m.n_cells)
    throw Error(fmt::format("internal: {}: checkpoint committed with {} of its {} cells", m.path, m.cells, m.n_cells),
                ExitCode::internal);
  try {
    m.real_sets.clear();
    m.int_sets.clear();
    h5::check_write(H5Fflush(m.file, H5F_SCOPE_GLOBAL), m.file, "cannot write checkpoint");
  } catch (const Error& e) {
    m.fail(e);
  }
  m.close();
  m.finished = true;
  std::error_code ec;
  std::filesystem::rename(m.tmp, m.path, ec);
  if (ec) {
    std::remove(m.tmp.c_str());
    throw Error(fmt::format("{}: cannot rename checkpoint into place: {}", m.path, ec.message()), ExitCode::runtime);
  }
}

// Written to `path`.tmp then renamed, so a crash never leaves a half-written
// checkpoint under the final name.
void write_checkpoint(const std::string& path, const Checkpoint& cp) {
  CheckpointWriter w(path, cp, 0, {}, {});
  w.commit();
}

struct CheckpointReader::Impl {
  std::string path;
  Handle file, reals_group, ints_group;
  Checkpoint header;
  struct Array {
    Handle set;
    std::size_t size = 0;
  };
  std::map<std::string, Array> reals, ints;
  const Array& array(const std::map<std::string, Array>& arrays, const char* group, const std::string& key) const {
    auto it = arrays.find(key);
    if (it == arrays.end()) throw InputError(fmt::format("{}: no checkpoint dataset '{}/{}'", path, group, key));
    return it->second;
  }
};

CheckpointReader::CheckpointReader(const std::string& path) : impl_(std::make_unique<Impl>()) {
  h5::QuietErrors quiet;
  auto& m = *impl_;
  m.path = path;
  if (!std::filesystem::exists(path)) throw InputError(fmt::format("{}: no checkpoint file", path));
  if (H5Fis_hdf5(path.c_str()) <= 0) throw InputError(fmt::format("{}: not an HDF5 file (or truncated)", path));
  m.file = Handle(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT));
  if (!m.file.valid()) throw InputError(fmt::format("{}: cannot open checkpoint", path));
  if (!h5::has_attr(m.file, "format") || h5::read_attr_string(m.file, "format", path) != "cellfield-checkpoint")
    throw InputError(fmt::format("{}: not a cellfield checkpoint", path));
  const long version = h5::read_attr_long(m.file, "format_version", path);
  if (version > kCheckpointFormatVersion)
    throw InputError(fmt::format("{}: checkpoint format version {} is newer than supported ({})", path, version,
                                 kCheckpointFormatVersion));
  std::error_code size_ec;
  const auto file_size = std::filesystem::file_size(path, size_ec);
  auto& cp = m.header;
  cp.step = h5::read_attr_long(m.file, "step", path);
  cp.time = h5::read_attr_double(m.file, "time", path);
  cp.n_frames = h5::read_attr_long(m.file, "n_frames", path);
  cp.params_toml = h5::read_attr_string(m.file, "toml", path);
  for (const char* group : {"reals", "ints"}) {
    Handle& g = std::string(group) == "reals" ? m.reals_group : m.ints_group;
    auto& arrays = std::string(group) == "reals" ? m.reals : m.ints;
    g = Handle(h5::check(H5Gopen2(m.file, group, H5P_DEFAULT), path + ": missing group " + group));
    std::vector<std::string> names;
    H5Literate(g, H5_INDEX_NAME, H5_ITER_INC, nullptr, collect_names, &names);
    for (const auto& name : names) {
      Handle d(h5::check(H5Dopen2(g, name.c_str(), H5P_DEFAULT), path + ": cannot open " + name));
      const auto dd = h5::dims(d);
      const std::size_t n = dd.empty() ? 1 : dd[0];
      // Checkpoints are written uncompressed: a dataset cannot hold more 8-byte
      // values than the file has bytes (a damaged header asked for 2^45; found
      // by fuzz_trajectory).
      if (dd.size() > 1 || double(n) * 8 > double(file_size))
        throw InputError(
            fmt::format("{}: checkpoint dataset '{}/{}' has an impossible size (damaged file?)", path, group, name));
      arrays[name] = Impl::Array{std::move(d), n};
    }
  }
}

CheckpointReader::~CheckpointReader() = default;
const Checkpoint& CheckpointReader::header() const { return impl_->header; }

std::size_t CheckpointReader::size(const std::string& key) const {
  if (auto it = impl_->reals.find(key); it != impl_->reals.end()) return it->second.size;
  if (auto it = impl_->ints.find(key); it != impl_->ints.end()) return it->second.size;
  return 0;
}

std::vector<double> CheckpointReader::reals(const std::string& key, std::size_t first, std::size_t count) const {
  h5::QuietErrors quiet;
  const auto& a = impl_->array(impl_->reals, "reals", key);
  std::vector<double> v(first <= a.size && count <= a.size - first ? count : 0);
  h5::read_part(a.set, key, first, count, H5T_NATIVE_DOUBLE, v.data(), impl_->path);
  return v;
}

std::vector<long long> CheckpointReader::ints(const std::string& key, std::size_t first, std::size_t count) const {
  h5::QuietErrors quiet;
  const auto& a = impl_->array(impl_->ints, "ints", key);
  std::vector<long long> v(first <= a.size && count <= a.size - first ? count : 0);
  h5::read_part(a.set, key, first, count, H5T_NATIVE_LLONG, v.data(), impl_->path);
  return v;
}

std::vector<std::string> CheckpointReader::real_keys() const {
  std::vector<std::string> k;
  for (const auto& kv : impl_->reals) k.push_back(kv.first);
  return k;
}

std::vector<std::string> CheckpointReader::int_keys() const {
  std::vector<std::string> k;
  for (const auto& kv : impl_->ints) k.push_back(kv.first);
  return k;
}

Checkpoint read_checkpoint(const std::string& path) {
  const CheckpointReader r(path);
  Checkpoint cp = r.header();
  for (const auto& [k, a] : r.impl_->reals) cp.reals[k] = r.reals(k, 0, a.size);
  for (const auto& [k, a] : r.impl_->ints) cp.ints[k] = r.ints(k, 0, a.size);
  return cp;
}

}  // namespace cellfield::io
