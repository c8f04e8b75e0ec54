#include <gtest/gtest.h>
#include <unistd.h>
#include <hdf5.h>

#include <filesystem>
#include <fstream>

#include "cellfield/io/error.hpp"
#include "cellfield/io/table.hpp"
#include "cellfield/io/trajectory.hpp"

using namespace cellfield;
namespace fs = std::filesystem;

namespace {
io::TrajectoryLayout layout() {
  io::TrajectoryLayout l;
  l.grid = {40, 30, 0.25, true};
  l.n_cells = 2;
  l.patch_size = 8;
  l.model = "random";
  l.energy_terms = {"cahn_hilliard", "interaction"};
  return l;
}
io::Frame frame(int k) {
  io::Frame f;
  f.time = 0.5 * k;
  f.step = 10 * k;
  f.energy = {{"cahn_hilliard", 1.0 + k}, {"interaction", 0.25 * k}};
  for (int i = 0; i < 2; ++i) {
    io::CellRecord c;
    c.label = i;
    c.patch = {-3 + 5 * i + k, 35 - k, 8, 8};
    for (int j = 0; j < 64; ++j) c.phi.push_back(float(std::sin(0.1 * j + i + k)));
    c.com = {1.0 * i + k, 2.0};
    c.velocity = {0.1, -0.2 * k};
    c.polarity = {1.0, 0.0};
    c.orientation = 0.3 * i;
    f.cells.push_back(c);
  }
  return f;
}
io::Params params() {
  io::ParamRegistry r;
  r.real("physics.Ca", 0.018, 0, 1, "1", "capillary number");
  return io::parse_params(r, "", "test");
}
std::string tmp(const std::string& name) {
  return (fs::temp_directory_path() / (std::to_string(getpid()) + "_" + name)).string();
}
}  // namespace

TEST(Trajectory, RoundTripEveryField) {
  const auto path = tmp("cf_traj_roundtrip.h5");
  {
    io::TrajectoryWriter w(path, layout(), params());
    for (int k = 0; k < 3; ++k) w.append(frame(k));
  }
  ASSERT_TRUE(io::is_cellfield_trajectory(path));
  io::TrajectoryReader r(path);
  ASSERT_EQ(r.n_frames(), 3);
  EXPECT_EQ(r.format_version(), 1);  // full level sets: version 1
  EXPECT_NE(r.params_toml().find("Ca = 0.018"), std::string::npos);
  for (int k = 0; k < 3; ++k) {
    const auto a = frame(k), b = r.read(k);
    EXPECT_EQ(b.time, a.time);
    EXPECT_EQ(b.step, a.step);
    EXPECT_EQ(b.energy, a.energy);
    EXPECT_EQ(b.grid.nx, 40);
    EXPECT_TRUE(b.grid.periodic);
    for (int i = 0; i < 2; ++i) {
      EXPECT_EQ(b.cells[i].phi, a.cells[i].phi);
      EXPECT_EQ(b.cells[i].patch.ox, a.cells[i].patch.ox);
      EXPECT_EQ(b.cells[i].patch.oy, a.cells[i].patch.oy);
      EXPECT_EQ(b.cells[i].com, a.cells[i].com);
      EXPECT_EQ(b.cells[i].velocity, a.cells[i].velocity);
      EXPECT_EQ(b.cells[i].orientation, a.cells[i].orientation);
    }
  }
  EXPECT_THROW(r.read(3), InputError);
  fs::remove(path);
}

TEST(Trajectory, NewerFormatVersionRefused) {
  const auto path = tmp("cf_traj_newer.h5");
  { io::TrajectoryWriter w(path, layout(), params()); }
  {
    hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    ASSERT_GE(f, 0);
    hid_t a = H5Aopen(f, "format_version", H5P_DEFAULT);
    long long v = io::kTrajectoryFormatVersion + 1;
    H5Awrite(a, H5T_NATIVE_LLONG, &v);
    H5Aclose(a);
    H5Fclose(f);
  }
  try {
    io::TrajectoryReader r(path);
    FAIL() << "accepted a newer format";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("newer"), std::string::npos) << e.what();
  }
  fs::remove(path);
}

TEST(Trajectory, ForeignAndTruncatedFilesRefused) {
  const auto foreign = tmp("cf_foreign.h5");
  {
    hid_t f = H5Fcreate(foreign.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    H5Fclose(f);
  }
  EXPECT_FALSE(io::is_cellfield_trajectory(foreign));
  EXPECT_THROW(io::TrajectoryReader r(foreign), InputError);
  const auto good = tmp("cf_trunc_src.h5");
  {
    io::TrajectoryWriter w(good, layout(), params());
    for (int k = 0; k < 3; ++k) w.append(frame(k));
  }
  const auto trunc = tmp("cf_trunc.h5");
  {
    std::ifstream in(good, std::ios::binary);
    std::string data((std::istreambuf_iterator<char>(in)), {});
    std::ofstream out(trunc, std::ios::binary);
    out.write(data.data(), std::streamsize(data.size() / 3));
  }
  EXPECT_THROW(
      {
        io::TrajectoryReader r(trunc);
        for (int k = 0; k < r.n_frames(); ++k) r.read(k);
      },
      InputError);
  EXPECT_THROW(io::TrajectoryReader r(tmp("cf_does_not_exist.h5")), InputError);
  for (const auto& p : {foreign, good, trunc}) fs::remove(p);
}

TEST(Checkpoint, RoundTripAndAtomicName) {
  const auto path = tmp("cf_ckpt.h5");
  io::Checkpoint cp;
  cp.step = 42;
  cp.time = 0.84;
  cp.n_frames = 3;
  cp.params_toml = "a = 1\n";
  cp.reals["phi"] = {1.0, -2.5, 3.25};
  cp.ints["offset"] = {-7, 9};
  io::write_checkpoint(path, cp);
  EXPECT_FALSE(fs::exists(path + ".tmp"));
  const auto b = io::read_checkpoint(path);
  EXPECT_EQ(b.step, 42);
  EXPECT_EQ(b.time, 0.84);
  EXPECT_EQ(b.reals, cp.reals);
  EXPECT_EQ(b.ints, cp.ints);
  fs::remove(path);
}

// io::write_hdf5_arrays (analyze flow's strain.h5): shapes, values and
// attributes as given, read back with the HDF5 C API; staged while an
// OutputBatch is open; a failed write names the file and leaves nothing.
TEST(Hdf5Arrays, RoundTripStagedAndFailureNamesTheFile) {
  const fs::path dir = fs::temp_directory_path() / ("cf_h5arrays_" + std::to_string(getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string path = (dir / "a.h5").string();
  io::Hdf5Arrays doc;
  doc.arrays = {{"m", {2, 3}, {1, 2, 3, 4, 5, 6.5}}, {"c", {3}, {-1, 0, 1}}};
  doc.integer_attributes = {{"n", 7}};
  doc.real_attributes = {{"box", 8.25}};
  {
    io::OutputBatch batch;
    io::write_hdf5_arrays(doc, path);
    EXPECT_FALSE(fs::exists(path)) << "renamed before the batch's commit";
    batch.commit();
  }
  ASSERT_TRUE(fs::exists(path));
  const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  const hid_t d = H5Dopen2(f, "m", H5P_DEFAULT);
  const hid_t sp = H5Dget_space(d);
  hsize_t dims[2] = {0, 0};
  ASSERT_EQ(H5Sget_simple_extent_ndims(sp), 2);
  H5Sget_simple_extent_dims(sp, dims, nullptr);
  EXPECT_EQ(dims[0], 2u);
  EXPECT_EQ(dims[1], 3u);
  std::vector<double> m(6);
  H5Dread(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, m.data());
  EXPECT_EQ(m, doc.arrays[0].values);
  H5Sclose(sp);
  H5Dclose(d);
  long long n = 0;
  double box = 0;
  const hid_t an = H5Aopen(f, "n", H5P_DEFAULT), ab = H5Aopen(f, "box", H5P_DEFAULT);
  H5Aread(an, H5T_NATIVE_LLONG, &n);
  H5Aread(ab, H5T_NATIVE_DOUBLE, &box);
  EXPECT_EQ(n, 7);
  EXPECT_EQ(box, 8.25);
  H5Aclose(an);
  H5Aclose(ab);
  H5Fclose(f);

  const std::string bad = (dir / "missing" / "b.h5").string();
  try {
    io::write_hdf5_arrays(doc, bad);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::runtime);
    EXPECT_EQ(std::string(e.what()).rfind(bad + ": cannot create file", 0), 0u) << e.what();
  }
  EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator()), 1);
  fs::remove_all(dir);
}

// io::phase_maps (export-vtk's phi_sum and label images) on two constructed
// cells on a periodic 8 x 6 grid: one wraps around the right edge, they
// overlap on one column. Neither patch's ring is a far field, so each weighs
// (phi + 0.99) / 1.99 (io::cell_weight with the far field -1).
TEST(PhaseMaps, SumAndLabelOfOverlappingAndWrappedCells) {
  io::Frame f;
  f.grid = {8, 6, 1.0, true};
  io::CellRecord a, b;
  a.label = 4;
  a.patch = {6, 1, 3, 2};  // columns 6, 7, 0 (wrapped), rows 1-2
  a.phi = {1, 1, 0.5, 1, 1, 0.5};
  b.label = 9;
  b.patch = {0, 1, 2, 1};  // columns 0-1, row 1
  b.phi = {0.75, -1};      // weight 1.74 / 1.99 at (0, 1), 0 at (1, 1)
  f.cells = {a, b};
  const io::PhaseMaps m = io::phase_maps(f);
  ASSERT_EQ(m.phi_sum.size(), 48u);
  auto at = [&](int x, int y) { return std::size_t(y) * 8 + x; };
  const double half = 1.49 / 1.99, b0 = 1.74 / 1.99;
  EXPECT_DOUBLE_EQ(m.phi_sum[at(6, 1)], 1.0);
  EXPECT_EQ(m.label[at(6, 1)], 4);
  EXPECT_DOUBLE_EQ(m.phi_sum[at(0, 1)], half + b0);  // wrapped cell a, and b
  EXPECT_EQ(m.label[at(0, 1)], 9);                   // b's weight beats a's
  EXPECT_DOUBLE_EQ(m.phi_sum[at(0, 2)], half);
  EXPECT_EQ(m.label[at(0, 2)], 4);
  EXPECT_DOUBLE_EQ(m.phi_sum[at(1, 1)], 0.0);
  EXPECT_EQ(m.label[at(1, 1)], -1);
  EXPECT_EQ(m.label[at(3, 3)], -1);
  double total = 0;
  for (double v : m.phi_sum) total += v;
  EXPECT_DOUBLE_EQ(total, 4 * 1.0 + 2 * half + b0);
}
