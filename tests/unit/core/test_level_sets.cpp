// The two storages of the level sets in a trajectory (docs/file-format.md):
// full (float32, every patch point) round-trips exactly; compact (the box of
// |phi - far field| > tolerance, int16 in multiples of a power-of-two quantum, one far-field
// value per cell outside it) round-trips within half a quantum inside the box
// and within the tolerance outside, is idempotent, and is much smaller.
#include <gtest/gtest.h>
#include <hdf5.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>

#include "cellfield/io/error.hpp"
#include "cellfield/io/trajectory.hpp"

using namespace cellfield;
namespace fs = std::filesystem;

namespace {
constexpr int kL = 48, kN = 3;
std::string tmp(const std::string& name) {
  return (fs::temp_directory_path() / (std::to_string(getpid()) + "_" + name)).string();
}
io::TrajectoryLayout layout(io::LevelSetStorage s) {
  io::TrajectoryLayout l;
  l.grid = {96, 96, 0.25, true};
  l.n_cells = kN;
  l.patch_size = kL;
  l.model = "polar";
  l.energy_terms = {"cahn_hilliard"};
  l.cell_fields = {"Px", "Py"};
  l.level_sets = s;
  return l;
}
// Discs with the equilibrium profile tanh(n / (sqrt(2) eps)), eps = 1.2 points,
// radius 9 + 2i points, off-centre; cell 1 has its far field at -1.002; the
// fields are smooth and decay outside, Py of cell 2 reaches 3 (a larger quantum).
io::Frame frame(int k) {
  io::Frame f;
  f.time = k;
  f.step = k;
  f.energy = {{"cahn_hilliard", 1.0}};
  for (int i = 0; i < kN; ++i) {
    io::CellRecord c;
    c.label = i;
    c.patch = {10 * i - 5, 7 + k, kL, kL};
    const double cx = 22.3 + i + 0.5 * k, cy = 25.1 - i, R = 9.0 + 2 * i, eps = 1.2;
    for (int b = 0; b < kL; ++b)
      for (int a = 0; a < kL; ++a) {
        const double r = std::hypot(a - cx, b - cy);
        double phi = std::tanh((R - r) / (std::sqrt(2.0) * eps));
        if (i == 1) phi = phi * 1.001 - 0.001;
        c.phi.push_back(float(phi));
        const double in = 0.5 * (1 + std::tanh((R - r) / 3.0));
        c.fields["Px"].push_back(float(0.8 * in * std::cos(0.1 * a)));
        c.fields["Py"].push_back(float((i == 2 ? 3.0 : 0.7) * in * std::sin(0.13 * b + k)));
      }
    c.com = {1.0 * i, 2.0};
    c.velocity = {0.0, 0.0};
    c.polarity = {1.0, 0.0};
    c.orientation = 0.0;
    f.cells.push_back(c);
  }
  return f;
}
void write(const std::string& path, io::LevelSetStorage s, const std::vector<io::Frame>& frames) {
  io::TrajectoryWriter w(path, layout(s), io::Params{});
  for (const auto& f : frames) w.append(f);
}
std::vector<io::Frame> frames() { return {frame(0), frame(1), frame(2)}; }
}  // namespace

TEST(LevelSets, FullRoundTripIsExact) {
  const auto path = tmp("cf_ls_full.h5");
  write(path, io::LevelSetStorage::full, frames());
  io::TrajectoryReader r(path);
  EXPECT_EQ(r.format_version(), 1);  // still readable by readers of version 1
  EXPECT_EQ(r.layout().level_sets, io::LevelSetStorage::full);
  ASSERT_EQ(r.n_frames(), 3);
  for (int k = 0; k < 3; ++k) {
    const auto a = frame(k), b = r.read(k);
    for (int i = 0; i < kN; ++i) {
      EXPECT_EQ(b.cells[i].phi, a.cells[i].phi);
      EXPECT_EQ(b.cells[i].fields, a.cells[i].fields);
    }
  }
  fs::remove(path);
}

TEST(LevelSets, CompactRoundTripWithinTheStatedPrecision) {
  const auto path = tmp("cf_ls_compact.h5");
  write(path, io::LevelSetStorage::compact, frames());
  io::TrajectoryReader r(path);
  EXPECT_EQ(r.format_version(), 2);
  EXPECT_EQ(r.layout().level_sets, io::LevelSetStorage::compact);
  EXPECT_EQ(r.layout().level_set_tolerance, 0.01);
  ASSERT_EQ(r.n_frames(), 3);
  const double q = io::kLevelSetQuantum, tol = 0.01;
  double max_err_phi = 0;
  for (int k = 0; k < 3; ++k) {
    const auto a = frame(k), b = r.read(k);
    for (int i = 0; i < kN; ++i) {
      const auto& pa = a.cells[i].phi;
      const auto& pb = b.cells[i].phi;
      ASSERT_EQ(pb.size(), pa.size());
      EXPECT_EQ(b.cells[i].patch.ox, a.cells[i].patch.ox);
      const double far = io::far_field_value(pa.data(), kL);
      EXPECT_NEAR(far, i == 1 ? -1.002 : -1.0, 1e-6);
      for (std::size_t j = 0; j < pa.size(); ++j) {
        const double e = std::abs(double(pb[j]) - pa[j]);
        max_err_phi = std::max(max_err_phi, e);
        // Where phi departs from the far field by more than the tolerance
        // (and half a quantum) the value is stored: within half a quantum.
        if (std::abs(pa[j] - far) > tol + q / 2)
          EXPECT_LE(e, q / 2 + 1e-7) << "k " << k << " cell " << i << " point " << j;
        // Everywhere else it is the far-field value: within the tolerance.
        EXPECT_LE(e, tol + q / 2 + 1e-7) << "k " << k << " cell " << i << " point " << j;
      }
      for (const char* fld : {"Px", "Py"}) {
        const auto& fa = a.cells[i].fields.at(fld);
        const auto& fb = b.cells[i].fields.at(fld);
        // Inside the box: half the field's quantum (2^-14, or 2^-13 for |Py| up to 3).
        const double qf = (i == 2 && std::string(fld) == "Py") ? 2 * q : q;
        for (std::size_t j = 0; j < fa.size(); ++j)
          if (std::abs(pa[j] - far) > tol + q / 2)
            EXPECT_LE(std::abs(double(fb[j]) - fa[j]), qf / 2 + 1e-7) << fld << " " << j;
      }
    }
  }
  EXPECT_GT(max_err_phi, 1e-3);  // lossy outside the box, as documented
  fs::remove(path);
}

TEST(LevelSets, CompactIsIdempotentAndSmaller) {
  const auto full = tmp("cf_ls_size_full.h5"), c1 = tmp("cf_ls_c1.h5"), c2 = tmp("cf_ls_c2.h5");
  write(full, io::LevelSetStorage::full, frames());
  write(c1, io::LevelSetStorage::compact, frames());
  std::vector<io::Frame> decoded;
  {
    io::TrajectoryReader r(c1);
    for (int k = 0; k < r.n_frames(); ++k) decoded.push_back(r.read(k));
  }
  // Decoding and encoding again gives the same values (a resumed run rewrites
  // its frames this way).
  write(c2, io::LevelSetStorage::compact, decoded);
  io::TrajectoryReader r2(c2);
  ASSERT_EQ(r2.n_frames(), 3);
  for (int k = 0; k < 3; ++k) {
    const auto b = r2.read(k);
    for (int i = 0; i < kN; ++i) {
      EXPECT_TRUE(b.cells[i].phi == decoded[k].cells[i].phi) << "frame " << k << " cell " << i;
      EXPECT_TRUE(b.cells[i].fields == decoded[k].cells[i].fields) << "frame " << k << " cell " << i;
    }
  }
  EXPECT_LT(fs::file_size(c1) * 3, fs::file_size(full)) << fs::file_size(c1) << " vs " << fs::file_size(full);
  for (const auto& p : {full, c1, c2}) fs::remove(p);
}

// A cell whose interface reaches the patch's outer ring (its box spans the
// patch): encoding its decoded frame again must still give the same values and
// far-field value. (Before the frames carried the value they were read with,
// the ring's median then mixed in values of the box: a resumed run rewrote the
// far field of such frames, e.g. -0.99882 for -0.99887.)
TEST(LevelSets, CompactIsIdempotentWhereTheBoxReachesThePatchEdge) {
  io::Frame f = frame(0);
  for (int i = 0; i < kN; ++i)
    for (int b = 0; b < kL; ++b)
      for (int a = 0; a < kL; ++a) {
        // A disc of radius 20 + i in the 48-point patch: its profile has not
        // reached the far field at the ring, so the box is the whole patch.
        const double r = std::hypot(a - 23.6, b - 24.2);
        f.cells[i].phi[std::size_t(b) * kL + a] = float(std::tanh((20.0 + i - r) / (std::sqrt(2.0) * 1.2)));
      }
  const auto c1 = tmp("cf_ls_edge1.h5"), c2 = tmp("cf_ls_edge2.h5"), c3 = tmp("cf_ls_edge3.h5");
  write(c1, io::LevelSetStorage::compact, {f});
  const io::Frame d1 = io::TrajectoryReader(c1).read(0);
  write(c2, io::LevelSetStorage::compact, {d1});
  const io::Frame d2 = io::TrajectoryReader(c2).read(0);
  write(c3, io::LevelSetStorage::compact, {d2});
  const io::Frame d3 = io::TrajectoryReader(c3).read(0);
  for (int i = 0; i < kN; ++i) {
    EXPECT_EQ(d1.cells[i].far_value.at("phi"), d2.cells[i].far_value.at("phi")) << "cell " << i;
    EXPECT_TRUE(d2.cells[i].phi == d1.cells[i].phi) << "cell " << i;
    EXPECT_TRUE(d3.cells[i].phi == d1.cells[i].phi) << "cell " << i;
    EXPECT_TRUE(d2.cells[i].fields == d1.cells[i].fields) << "cell " << i;
    // The box does reach the edge (the case this test is for): the ring's
    // values are not the far-field value.
    EXPECT_GT(std::abs(d1.cells[i].phi[std::size_t(24) * kL] - d1.cells[i].far_value.at("phi")), 1e-3f) << i;
  }
  // Re-embedded in a larger patch, the new points take that value.
  const io::CellRecord big = io::reembed_cell(d1.cells[0], kL + 8);
  EXPECT_EQ(big.phi[0], d1.cells[0].far_value.at("phi"));
  for (const auto& p : {c1, c2, c3}) fs::remove(p);
}

// A version-1 file written by cellfield before the compact form existed (a
// copy of the fuzzer's seed traj1.h5 as tests/fuzz/make_seeds.cpp wrote it
// then: phi = sin(j + i + k), Px = phi; kept apart so that re-seeding the
// fuzzer does not replace it).
TEST(LevelSets, VersionOneFileStillReads) {
  io::TrajectoryReader r(std::string(CELLFIELD_SOURCE_DIR) + "/tests/unit/core/data/trajectory_v1.h5");
  EXPECT_EQ(r.format_version(), 1);
  EXPECT_EQ(r.layout().level_sets, io::LevelSetStorage::full);
  ASSERT_EQ(r.n_frames(), 2);
  for (int k = 0; k < 2; ++k) {
    const auto f = r.read(k);
    ASSERT_EQ(f.cells.size(), 2u);
    for (int i = 0; i < 2; ++i) {
      ASSERT_EQ(f.cells[i].phi.size(), 16u);
      for (int j = 0; j < 16; ++j) {
        EXPECT_EQ(f.cells[i].phi[j], float(std::sin(j + i + k)));
        EXPECT_EQ(f.cells[i].fields.at("Px")[j], float(std::sin(j + i + k)));
      }
    }
  }
}

TEST(LevelSets, DamagedBoxRefused) {
  const auto path = tmp("cf_ls_damaged.h5");
  write(path, io::LevelSetStorage::compact, frames());
  {
    hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    ASSERT_GE(f, 0);
    hid_t d = H5Dopen2(f, "frames/box", H5P_DEFAULT);
    std::vector<int> box(3 * kN * 4);
    H5Dread(d, H5T_NATIVE_INT, H5S_ALL, H5S_ALL, H5P_DEFAULT, box.data());
    box[4 * kN + 2] = kL;  // frame 1, cell 0: as wide as the patch from a0 > 0
    H5Dwrite(d, H5T_NATIVE_INT, H5S_ALL, H5S_ALL, H5P_DEFAULT, box.data());
    H5Dclose(d);
    H5Fclose(f);
  }
  io::TrajectoryReader r(path);
  EXPECT_NO_THROW(r.read(0));
  try {
    r.read(1);
    FAIL() << "accepted a box outside its patch";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("invalid level-set box"), std::string::npos) << e.what();
  }
  fs::remove(path);
}

TEST(LevelSets, ReembedKeepsValuesAndPadsWithTheFarField) {
  io::CellRecord c = frame(0).cells[1];
  const auto big = io::reembed_cell(c, kL + 16);
  EXPECT_EQ(big.patch.w, kL + 16);
  EXPECT_EQ(big.patch.ox, c.patch.ox - 8);
  const double far = io::far_field_value(c.phi.data(), kL);
  EXPECT_NEAR(far, -1.002, 1e-6);
  for (int b = 0; b < kL + 16; ++b)
    for (int a = 0; a < kL + 16; ++a) {
      const bool old = a >= 8 && a < kL + 8 && b >= 8 && b < kL + 8;
      const float v = big.phi[std::size_t(b) * (kL + 16) + a];
      if (old)
        EXPECT_EQ(v, c.phi[std::size_t(b - 8) * kL + a - 8]);
      else
        EXPECT_EQ(v, float(far));
    }
  const auto back = io::reembed_cell(big, kL);
  EXPECT_EQ(back.phi, c.phi);
  EXPECT_EQ(back.fields, c.fields);
  EXPECT_EQ(back.patch.ox, c.patch.ox);
}
