// Trajectories and checkpoints written in pieces (docs/file-format.md): a frame
// streamed in batches of cells, in both level-set storages, gives the file
// append() gives (the same bytes; every dataset's shape, type and values); a frame that misses a
// cell is refused and not counted; a checkpoint streamed by cell ranges is the
// one write_checkpoint writes, its reader's hyperslabs are slices of the whole
// arrays, and an uncommitted writer leaves the previous checkpoint as it was.
#include <gtest/gtest.h>
#include <hdf5.h>
#include <unistd.h>

#include <cmath>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>

#include "cellfield/io/error.hpp"
#include "cellfield/io/trajectory.hpp"

using namespace cellfield;
namespace fs = std::filesystem;

namespace {
std::string tmp(const std::string& name) {
  return (fs::temp_directory_path() / (std::to_string(getpid()) + "_" + name)).string();
}
std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), {});
}

// --- Trajectories ------------------------------------------------------------
// 7 cells (batches of 3 leave one of 1) of 48^2 points: discs of radius 12-18
// points, whose compact boxes hold about 11000 values per frame and array, more
// than one chunk of 8192, so that a streamed frame writes whole chunks before
// its end. Every optional array is present: fields, scalars, solver stats, mask.
constexpr int kL = 48, kN = 7;
io::TrajectoryLayout layout(io::LevelSetStorage s, int n = kN) {
  io::TrajectoryLayout l;
  l.grid = {120, 96, 0.25, true};
  l.n_cells = n;
  l.patch_size = kL;
  l.model = "polar";
  l.energy_terms = {"cahn_hilliard", "interaction"};
  l.solver_stats = {"steps", "mean_tau"};
  l.cell_fields = {"Px", "Py"};
  l.cell_scalars = {"S11", "S12"};
  l.allowed.assign(std::size_t(l.grid.nx) * l.grid.ny, 1);
  l.allowed[5] = 0;
  l.level_sets = s;
  return l;
}
io::Frame make_frame(int k, int n) {
  io::Frame f;
  f.time = 0.25 * k;
  f.step = 5 * k;
  f.energy = {{"cahn_hilliard", 1.5 - 0.1 * k}, {"interaction", 0.01 * k}};
  f.solver = {{"steps", 5.0}, {"mean_tau", 0.05 + 0.001 * k}};
  for (int i = 0; i < n; ++i) {
    io::CellRecord c;
    c.label = i;
    c.patch = {13 * i - 5, 7 + 2 * k - i, kL, kL};
    const double cx = 23.3 + 0.2 * (i % 7) + 0.5 * k, cy = 24.1 - 0.3 * (i % 7), R = 12.0 + i % 7, eps = 1.2;
    for (int b = 0; b < kL; ++b)
      for (int a = 0; a < kL; ++a) {
        const double r = std::hypot(a - cx, b - cy);
        c.phi.push_back(float(std::tanh((R - r) / (std::sqrt(2.0) * eps))));
        const double in = 0.5 * (1 + std::tanh((R - r) / 3.0));
        c.fields["Px"].push_back(float(0.8 * in * std::cos(0.1 * a + i)));
        c.fields["Py"].push_back(float((i % 7 == 2 ? 3.0 : 0.7) * in * std::sin(0.13 * b + k)));
      }
    c.com = {cx + c.patch.ox, cy + c.patch.oy};
    c.velocity = {0.1 * i, -0.05 * k};
    c.polarity = {std::cos(0.4 * i), std::sin(0.4 * i)};
    c.orientation = 0.3 * i - 0.1 * k;
    c.scalars = {{"S11", 0.02 * i}, {"S12", -0.01 * k}};
    f.cells.push_back(c);
  }
  return f;
}
constexpr int kFrames = 3;
// Frame k of n cells, made once: the compiler may contract the arithmetic
// above into fused multiply-adds differently where it inlines it, so that two
// calls could differ in the last bit.
const io::Frame& frame(int k, int n = kN) {
  static std::map<std::pair<int, int>, io::Frame> made;
  auto it = made.find({k, n});
  if (it == made.end()) it = made.emplace(std::make_pair(k, n), make_frame(k, n)).first;
  return it->second;
}

// Writes kFrames frames with append() (batch = 0) or streamed in batches.
void write_trajectory(const std::string& path, io::LevelSetStorage s, int batch, int n = kN, int frames = kFrames) {
  io::TrajectoryWriter w(path, layout(s, n), io::Params{});
  for (int k = 0; k < frames; ++k) {
    const io::Frame& f = frame(k, n);
    if (batch == 0) {
      w.append(f);
      continue;
    }
    io::Frame header = f;
    header.cells.clear();
    w.begin_frame(header);
    for (int i = 0; i < n; i += batch)
      w.append_cells(std::vector<io::CellRecord>(f.cells.begin() + i, f.cells.begin() + std::min(n, i + batch)));
    w.end_frame();
    EXPECT_EQ(w.n_frames(), k + 1);
  }
}

// Every dataset of an HDF5 file: its shape, file type and raw bytes.
struct Dataset {
  std::vector<hsize_t> dims;
  hid_t type = -1;
  std::vector<unsigned char> bytes;
};
herr_t visit(hid_t loc, const char* name, const H5L_info_t*, void* data) {
  hid_t d = H5Dopen2(loc, name, H5P_DEFAULT);
  if (d < 0) return 0;  // a group
  Dataset ds;
  hid_t space = H5Dget_space(d);
  ds.dims.resize(std::size_t(std::max(0, H5Sget_simple_extent_ndims(space))));
  H5Sget_simple_extent_dims(space, ds.dims.data(), nullptr);
  ds.type = H5Dget_type(d);
  ds.bytes.resize(std::size_t(H5Sget_simple_extent_npoints(space)) * H5Tget_size(ds.type));
  if (!ds.bytes.empty()) H5Dread(d, ds.type, H5S_ALL, H5S_ALL, H5P_DEFAULT, ds.bytes.data());
  H5Sclose(space);
  H5Dclose(d);
  static_cast<std::map<std::string, Dataset>*>(data)->emplace(name, std::move(ds));
  return 0;
}
std::map<std::string, Dataset> datasets(const std::string& path) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  std::map<std::string, Dataset> out;
  hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  EXPECT_GE(f, 0) << path;
  H5Lvisit(f, H5_INDEX_NAME, H5_ITER_INC, visit, &out);
  H5Fclose(f);
  return out;
}
void expect_same_datasets(const std::string& a, const std::string& b) {
  auto da = datasets(a), db = datasets(b);
  ASSERT_EQ(da.size(), db.size());
  EXPECT_GE(da.size(), 15u);  // time, step, offset, com, ..., fields, scalars, solver
  for (auto& [name, x] : da) {
    ASSERT_TRUE(db.count(name)) << name;
    auto& y = db.at(name);
    EXPECT_EQ(x.dims, y.dims) << name;
    EXPECT_GT(H5Tequal(x.type, y.type), 0) << name;
    EXPECT_TRUE(x.bytes == y.bytes) << name;
    H5Tclose(x.type);
    H5Tclose(y.type);
  }
}
bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }
void expect_same_frame(const io::Frame& a, const io::Frame& b) {
  EXPECT_TRUE(same_bits(a.time, b.time));
  EXPECT_EQ(a.step, b.step);
  EXPECT_EQ(a.energy, b.energy);
  EXPECT_EQ(a.solver, b.solver);
  ASSERT_EQ(a.cells.size(), b.cells.size());
  for (std::size_t i = 0; i < a.cells.size(); ++i) {
    const auto &x = a.cells[i], &y = b.cells[i];
    EXPECT_EQ(x.patch.ox, y.patch.ox);
    EXPECT_EQ(x.patch.oy, y.patch.oy);
    EXPECT_EQ(x.phi, y.phi) << "cell " << i;
    EXPECT_EQ(x.fields, y.fields) << "cell " << i;
    EXPECT_EQ(x.scalars, y.scalars) << "cell " << i;
    EXPECT_EQ(x.com, y.com);
    EXPECT_EQ(x.velocity, y.velocity);
    EXPECT_EQ(x.polarity, y.polarity);
    EXPECT_TRUE(same_bits(x.orientation, y.orientation))
        << x.orientation << " vs " << y.orientation << ", cell " << i << " frame " << a.step;
  }
}
}  // namespace

class StreamedTrajectory : public ::testing::TestWithParam<io::LevelSetStorage> {};

namespace {
// Writes both files; the writers switch HDF5's object timestamps off, so the
// bytes do not depend on when (test: TrajectoryBytes.DoNotDependOnTheWallClock).
template <class Write>
void write_both(Write write) {
  write();
}
void expect_same_bytes(const std::string& a, const std::string& b) {
  const std::string x = slurp(a), y = slurp(b);
  ASSERT_EQ(x.size(), y.size()) << a << " and " << b;
  std::size_t p = 0;
  while (p < x.size() && x[p] == y[p]) ++p;
  EXPECT_EQ(p, x.size()) << a << " and " << b << " differ from byte " << p;
}
}  // namespace

// The same trajectory written in two different seconds of the wall clock gives
// the same bytes (HDF5 would otherwise stamp every group and dataset with the
// second it was created).
TEST(TrajectoryBytes, DoNotDependOnTheWallClock) {
  const auto a = tmp("cf_clock_a.h5"), b = tmp("cf_clock_b.h5");
  write_trajectory(a, io::LevelSetStorage::compact, 0);
  const std::time_t t0 = std::time(nullptr);
  while (std::time(nullptr) == t0) usleep(20000);
  write_trajectory(b, io::LevelSetStorage::compact, 0);
  expect_same_bytes(a, b);
  fs::remove(a);
  fs::remove(b);
}

TEST_P(StreamedTrajectory, BatchesOf1And3AndAllGiveTheFileOfAppend) {
  const auto s = GetParam();
  const auto whole = tmp("cf_stream_whole.h5");
  for (int batch : {1, 3, kN}) {
    SCOPED_TRACE("batch of " + std::to_string(batch));
    const auto path = tmp("cf_stream_" + std::to_string(batch) + ".h5");
    write_both([&] {
      write_trajectory(whole, s, 0);
      write_trajectory(path, s, batch);
    });
    expect_same_bytes(whole, path);
    EXPECT_GT(fs::file_size(path), std::uintmax_t(kFrames * kN * kL * kL / 4));
    expect_same_datasets(whole, path);
    if (s == io::LevelSetStorage::compact) {
      // The frames do cross a chunk of the ragged values (8192).
      EXPECT_GT(datasets(path).at("frames/phi_values").dims[0], 8192u * kFrames);
    }
    io::TrajectoryReader r(path), ref(whole);
    ASSERT_EQ(r.n_frames(), kFrames);
    for (int k = 0; k < kFrames; ++k) expect_same_frame(r.read(k), ref.read(k));
    fs::remove(path);
  }
  fs::remove(whole);
}

// A frame larger than HDF5's chunk cache (1 MiB per dataset), which then
// writes chunks to the file before the frame ends: full, 150 cells, 1.4 MB of
// float32 patches per array; compact, 400 cells, over 64 chunks of 8192
// values per array.
TEST_P(StreamedTrajectory, FrameLargerThanTheChunkCacheGivesTheSameBytesInAnyBatches) {
  const auto s = GetParam();
  const int n = s == io::LevelSetStorage::full ? 150 : 400;
  const auto whole = tmp("cf_stream_large_whole.h5");
  for (int batch : {1, 37}) {
    SCOPED_TRACE("batch of " + std::to_string(batch));
    const auto path = tmp("cf_stream_large.h5");
    write_both([&] {
      write_trajectory(whole, s, 0, n, 1);
      write_trajectory(path, s, batch, n, 1);
    });
    expect_same_bytes(whole, path);
    if (s == io::LevelSetStorage::compact) EXPECT_GT(datasets(path).at("frames/phi_values").dims[0], 64u * 8192u);
    EXPECT_GT(fs::file_size(path), std::uintmax_t(1) << 20);
    fs::remove(path);
  }
  fs::remove(whole);
}

TEST_P(StreamedTrajectory, FrameMissingACellIsRefusedAndNotCounted) {
  const auto s = GetParam();
  for (bool continue_after : {false, true}) {
    SCOPED_TRACE(continue_after ? "a frame follows the failed one" : "the writer closes after the failed frame");
    const auto path = tmp("cf_stream_missing.h5");
    {
      io::TrajectoryWriter w(path, layout(s), io::Params{});
      w.append(frame(0));
      w.append(frame(1));
      const io::Frame& f = frame(2);
      w.begin_frame(f);
      EXPECT_THROW(w.begin_frame(f), Error);  // frame 2 is not ended
      w.append_cells(std::vector<io::CellRecord>(f.cells.begin(), f.cells.begin() + 4));
      w.append_cells(std::vector<io::CellRecord>(f.cells.begin() + 4, f.cells.end() - 1));
      try {
        w.end_frame();
        FAIL() << "a frame of " << kN - 1 << " cells was accepted";
      } catch (const Error& e) {
        EXPECT_EQ(e.code(), ExitCode::internal);
        EXPECT_NE(std::string(e.what()).find("frame 2 ended with 6 of its 7 cells"), std::string::npos) << e.what();
      }
      EXPECT_EQ(w.n_frames(), 2);
      // The abandoned frame takes no more cells; too many cells are refused.
      EXPECT_THROW(w.append_cells({f.cells.back()}), Error);
      w.begin_frame(f);
      w.append_cells(std::vector<io::CellRecord>(f.cells.begin(), f.cells.begin() + 5));
      EXPECT_THROW(w.append_cells(std::vector<io::CellRecord>(f.cells.begin(), f.cells.begin() + 3)), Error);
      EXPECT_EQ(w.n_frames(), 2);
      if (continue_after) {
        w.begin_frame(frame(3));
        w.append_cells(frame(3).cells);
        w.end_frame();
        EXPECT_EQ(w.n_frames(), 3);
      }
    }
    // Frames 0, 1 (and 3) as append() alone writes them.
    const auto ref = tmp("cf_stream_missing_ref.h5");
    {
      io::TrajectoryWriter w(ref, layout(s), io::Params{});
      w.append(frame(0));
      w.append(frame(1));
      w.append(frame(3));
    }
    io::TrajectoryReader r(path), rr(ref);
    ASSERT_EQ(r.n_frames(), continue_after ? 3 : 2);
    for (int k = 0; k < r.n_frames(); ++k) expect_same_frame(r.read(k), rr.read(k));
    fs::remove(ref);
    EXPECT_THROW(r.read(r.n_frames()), InputError);
    fs::remove(path);
  }
}

INSTANTIATE_TEST_SUITE_P(Storage, StreamedTrajectory,
                         ::testing::Values(io::LevelSetStorage::full, io::LevelSetStorage::compact),
                         [](const auto& info) {
                           return std::string(info.param == io::LevelSetStorage::full ? "Full" : "Compact");
                         });

// --- Checkpoints -------------------------------------------------------------
namespace {
constexpr int kCells = 5, kCL = 6;
// A checkpoint of 5 cells: per cell phi (36 values), com (2), theta (1) and
// offset (2 ints); whole: area0, implicit_control and an int array. Values
// include -0.0, a NaN and the extremes, so that only a bitwise copy matches.
io::Checkpoint checkpoint(double shift) {
  io::Checkpoint cp;
  cp.step = 1234;
  cp.time = 12.34 + shift;
  cp.n_frames = 7;
  cp.params_toml = "[physics]\nCa = 0.018\n";
  auto& phi = cp.reals["phi"];
  for (int j = 0; j < kCells * kCL * kCL; ++j) phi.push_back(std::sin(0.37 * j + shift) / 3.0);
  phi[3] = -0.0;
  phi[40] = std::numeric_limits<double>::quiet_NaN();
  phi[41] = std::numeric_limits<double>::denorm_min();
  for (int i = 0; i < kCells; ++i) {
    cp.reals["com"].insert(cp.reals["com"].end(), {10.5 * i + shift, -3.25 * i});
    cp.reals["theta"].push_back(0.1 * i - shift);
    cp.ints["offset"].insert(cp.ints["offset"].end(), {-7 * i, 9 + i});
  }
  cp.reals["area0"] = {std::acos(-1.0) * 81, 1e300};
  cp.reals["implicit_control"] = {2, 0.01, 0.011, 0.0125};
  cp.ints["seed"] = {std::numeric_limits<long long>::min(), 42};
  return cp;
}
const std::map<std::string, std::size_t> kPerReal{{"phi", kCL* kCL}, {"com", 2}, {"theta", 1}};
const std::map<std::string, std::size_t> kPerInt{{"offset", 2}};

// The header and whole arrays of `cp`, without the per-cell ones.
io::Checkpoint header_of(const io::Checkpoint& cp) {
  io::Checkpoint h = cp;
  for (const auto& kv : kPerReal) h.reals.erase(kv.first);
  for (const auto& kv : kPerInt) h.ints.erase(kv.first);
  return h;
}
// Cells [first, first + count) of cp's per-cell arrays.
template <class T>
std::map<std::string, std::vector<T>> cells_of(const std::map<std::string, std::vector<T>>& all,
                                               const std::map<std::string, std::size_t>& per, int first, int count) {
  std::map<std::string, std::vector<T>> out;
  for (const auto& [k, m] : per) {
    const auto& v = all.at(k);
    out[k].assign(v.begin() + std::ptrdiff_t(first * m), v.begin() + std::ptrdiff_t((first + count) * m));
  }
  return out;
}
// Streams `cp` in cell ranges of the given sizes and commits.
void stream_checkpoint(const std::string& path, const io::Checkpoint& cp, const std::vector<int>& pieces) {
  io::CheckpointWriter w(path, header_of(cp), kCells, kPerReal, kPerInt);
  int first = 0;
  for (int count : pieces) {
    w.append_cells(first, count, cells_of(cp.reals, kPerReal, first, count), cells_of(cp.ints, kPerInt, first, count));
    first += count;
  }
  w.commit();
}
template <class T>
bool same_bits(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0;
}
void expect_same_checkpoint(const io::Checkpoint& a, const io::Checkpoint& b) {
  EXPECT_EQ(a.step, b.step);
  EXPECT_TRUE(same_bits(std::vector<double>{a.time}, std::vector<double>{b.time}));
  EXPECT_EQ(a.n_frames, b.n_frames);
  EXPECT_EQ(a.params_toml, b.params_toml);
  ASSERT_EQ(a.reals.size(), b.reals.size());
  ASSERT_EQ(a.ints.size(), b.ints.size());
  for (const auto& [k, v] : a.reals) {
    ASSERT_TRUE(b.reals.count(k)) << k;
    EXPECT_TRUE(same_bits(v, b.reals.at(k))) << "reals/" << k;
  }
  for (const auto& [k, v] : a.ints) {
    ASSERT_TRUE(b.ints.count(k)) << k;
    EXPECT_TRUE(same_bits(v, b.ints.at(k))) << "ints/" << k;
  }
}
}  // namespace

TEST(StreamedCheckpoint, PiecesGiveTheCheckpointOfWriteCheckpoint) {
  const auto whole = tmp("cf_ckpt_whole.h5"), pieces = tmp("cf_ckpt_pieces.h5");
  const io::Checkpoint cp = checkpoint(0.0);
  for (const std::vector<int>& sizes : {std::vector<int>{1, 3, 1}, {kCells}, {1, 1, 1, 1, 1}, {0, 2, 0, 3}}) {
    write_both([&] {
      io::write_checkpoint(whole, cp);
      stream_checkpoint(pieces, cp, sizes);
    });
    expect_same_bytes(whole, pieces);
    EXPECT_FALSE(fs::exists(pieces + ".tmp"));
    EXPECT_GT(fs::file_size(pieces), std::uintmax_t(kCells * kCL * kCL * 8));
    expect_same_checkpoint(io::read_checkpoint(whole), cp);
    expect_same_checkpoint(io::read_checkpoint(pieces), cp);
  }
  fs::remove(whole);
  fs::remove(pieces);
}

TEST(StreamedCheckpoint, ReaderHyperslabsAreSlicesOfTheWholeArrays) {
  const auto path = tmp("cf_ckpt_reader.h5");
  const io::Checkpoint cp = checkpoint(0.5);
  stream_checkpoint(path, cp, {2, 3});
  const io::CheckpointReader r(path);
  const auto& h = r.header();
  EXPECT_EQ(h.step, cp.step);
  EXPECT_EQ(h.time, cp.time);
  EXPECT_EQ(h.n_frames, cp.n_frames);
  EXPECT_EQ(h.params_toml, cp.params_toml);
  EXPECT_TRUE(h.reals.empty());
  EXPECT_TRUE(h.ints.empty());
  EXPECT_EQ(r.real_keys(), (std::vector<std::string>{"area0", "com", "implicit_control", "phi", "theta"}));
  EXPECT_EQ(r.int_keys(), (std::vector<std::string>{"offset", "seed"}));
  EXPECT_EQ(r.size("absent"), 0u);
  for (const auto& [k, v] : cp.reals) {
    ASSERT_EQ(r.size(k), v.size()) << k;
    for (std::size_t first = 0; first <= v.size(); first += 1 + v.size() / 7)
      for (std::size_t count : {std::size_t(0), std::size_t(1), v.size() - first}) {
        if (count > v.size() - first) continue;
        const std::vector<double> want(v.begin() + std::ptrdiff_t(first), v.begin() + std::ptrdiff_t(first + count));
        EXPECT_TRUE(same_bits(r.reals(k, first, count), want)) << k << " [" << first << ", +" << count << ")";
      }
    EXPECT_THROW(r.reals(k, v.size() - 1, 2), InputError);
    EXPECT_THROW(r.reals(k, v.size() + 1, 0), InputError);
  }
  for (const auto& [k, v] : cp.ints) {
    ASSERT_EQ(r.size(k), v.size()) << k;
    for (std::size_t first = 0; first < v.size(); ++first) {
      const std::vector<long long> want(v.begin() + std::ptrdiff_t(first), v.end());
      EXPECT_EQ(r.ints(k, first, v.size() - first), want) << k;
    }
    EXPECT_THROW(r.ints(k, 0, v.size() + 1), InputError);
  }
  EXPECT_THROW(r.reals("offset", 0, 1), InputError);  // an int array, not a real one
  EXPECT_THROW(r.ints("absent", 0, 0), InputError);
  // A bad file: the errors of read_checkpoint.
  const auto text = tmp("cf_ckpt_text.h5");
  std::ofstream(text) << "not hdf5\n";
  for (const auto& bad : {text, tmp("cf_ckpt_absent.h5")}) {
    std::string a, b;
    try {
      io::read_checkpoint(bad);
    } catch (const InputError& e) {
      a = e.what();
    }
    try {
      io::CheckpointReader rb(bad);
    } catch (const InputError& e) {
      b = e.what();
    }
    EXPECT_FALSE(a.empty());
    EXPECT_EQ(a, b);
  }
  fs::remove(text);
  fs::remove(path);
}

TEST(StreamedCheckpoint, UncommittedWriterLeavesTheOldCheckpoint) {
  const auto path = tmp("cf_ckpt_uncommitted.h5");
  const io::Checkpoint old = checkpoint(0.0), next = checkpoint(1.0);
  io::write_checkpoint(path, old);
  const std::string before = slurp(path);
  {
    io::CheckpointWriter w(path, header_of(next), kCells, kPerReal, kPerInt);
    w.append_cells(0, 2, cells_of(next.reals, kPerReal, 0, 2), cells_of(next.ints, kPerInt, 0, 2));
    EXPECT_TRUE(fs::exists(path + ".tmp"));
    // Out of order, a wrong number of values, a missing array: refused.
    EXPECT_THROW(w.append_cells(3, 1, cells_of(next.reals, kPerReal, 3, 1), cells_of(next.ints, kPerInt, 3, 1)), Error);
    EXPECT_THROW(w.append_cells(2, 2, cells_of(next.reals, kPerReal, 2, 1), cells_of(next.ints, kPerInt, 2, 2)), Error);
    EXPECT_THROW(w.append_cells(2, 1, {}, cells_of(next.ints, kPerInt, 2, 1)), Error);
    // Every cell did not come: no commit.
    try {
      w.commit();
      FAIL() << "committed 2 of 5 cells";
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), ExitCode::internal);
    }
  }
  EXPECT_FALSE(fs::exists(path + ".tmp"));
  EXPECT_TRUE(slurp(path) == before);
  expect_same_checkpoint(io::read_checkpoint(path), old);
  // A writer given no cells at all, destroyed: the same.
  { io::CheckpointWriter w(path, header_of(next), kCells, kPerReal, kPerInt); }
  EXPECT_FALSE(fs::exists(path + ".tmp"));
  EXPECT_TRUE(slurp(path) == before);
  // And committed, it replaces the old one.
  stream_checkpoint(path, next, {5});
  expect_same_checkpoint(io::read_checkpoint(path), next);
  fs::remove(path);
}
