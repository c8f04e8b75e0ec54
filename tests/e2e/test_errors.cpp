// The table of bad inputs in docs/errors.md, row by row, through the
// `cellfield` executable: each bad input gives exit code 2 (usage / config),
// 3 (input data) or 4 (runtime) and one message naming the key, file, frame or
// label; inputs that look odd but are valid (non-contiguous labels, 64-bit or
// float labels, a 1-pixel cell) are analysed correctly. Inputs are built in a
// temporary folder with libtiff and the HDF5 C API.
#include <gtest/gtest.h>
#include <hdf5.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <tiffio.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <fstream>
#include <functional>
#include <iterator>
#include <limits>
#include <map>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "cellfield/io/label_image.hpp"
#include "cellfield/io/params.hpp"
#include "cellfield/io/trajectory.hpp"
#include "e2e/run_cli.hpp"
#include "temp_dir.hpp"

using namespace cellfield;
namespace fs = std::filesystem;
using synth::TempDir;

namespace {

using Result = test::CliResult;

// `cellfield ARGS`: exit code and combined output.
Result run(const std::string& args) { return test::run_cli(args); }

// Runs and checks the exit code and that every fragment is in the output.
void expect_failure(const std::string& args, int code, std::initializer_list<std::string> fragments) {
  const Result r = run(args);
  EXPECT_EQ(r.code, code) << args << "\n" << r.output;
  for (const auto& f : fragments)
    EXPECT_NE(r.output.find(f), std::string::npos) << "'" << f << "' not in:\n" << r.output;
  // One line, no HDF5 / libtiff diagnostics on the way.
  EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
  EXPECT_EQ(r.output.find("internal error"), std::string::npos) << r.output;
}

std::string write_text(const TempDir& tmp, const std::string& name, const std::string& text) {
  const auto path = tmp.file(name);
  std::ofstream(path) << text;
  return path;
}

const char* kSmall =
    "[domain]\nlx = 24.0\nly = 24.0\n[numerics]\npatch_size = 64\n[init]\nn_cells = 9\npacking = 0.6\n"
    "relax_time = 0.0\n[physics]\nv0 = 1.0\n[run]\nt_end = 0.01\n[output]\ndt = 0.01\n";

// A w x h label image of a cols x rows grid of blocks separated by 1-pixel gaps,
// block k (raster order) labelled labels[k].
io::LabelImage block_grid(int cols, int rows, int block, const std::vector<std::uint32_t>& labels) {
  io::LabelImage img;
  img.nx = cols * (block + 1) + 1;
  img.ny = rows * (block + 1) + 1;
  img.labels.assign(std::size_t(img.nx) * img.ny, 0);
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c)
      for (int y = 0; y < block; ++y)
        for (int x = 0; x < block; ++x)
          img.labels[std::size_t(1 + r * (block + 1) + y) * img.nx + 1 + c * (block + 1) + x] =
              labels[std::size_t(r * cols + c)];
  return img;
}

// One-page TIFF with raw samples of any integer/float type (the io writers
// cover only u8..u32, f32, f64).
template <class T>
void write_raw_tiff(const std::string& path, int nx, int ny, const std::vector<T>& px, int format) {
  TIFF* t = TIFFOpen(path.c_str(), "w");
  ASSERT_NE(t, nullptr);
  TIFFSetField(t, TIFFTAG_IMAGEWIDTH, std::uint32_t(nx));
  TIFFSetField(t, TIFFTAG_IMAGELENGTH, std::uint32_t(ny));
  TIFFSetField(t, TIFFTAG_BITSPERSAMPLE, int(8 * sizeof(T)));
  TIFFSetField(t, TIFFTAG_SAMPLEFORMAT, format);
  TIFFSetField(t, TIFFTAG_SAMPLESPERPIXEL, 1);
  TIFFSetField(t, TIFFTAG_PHOTOMETRIC, PHOTOMETRIC_MINISBLACK);
  TIFFSetField(t, TIFFTAG_PLANARCONFIG, PLANARCONFIG_CONTIG);
  TIFFSetField(t, TIFFTAG_ROWSPERSTRIP, std::uint32_t(ny));
  std::vector<T> row(nx);
  for (int y = 0; y < ny; ++y) {
    std::copy(px.begin() + std::size_t(y) * nx, px.begin() + std::size_t(y + 1) * nx, row.begin());
    ASSERT_GE(TIFFWriteScanline(t, row.data(), std::uint32_t(y), 0), 0);
  }
  TIFFClose(t);
}

// cells.csv -> rows of column name -> text.
std::vector<std::map<std::string, std::string>> read_csv(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  std::vector<std::string> cols;
  std::vector<std::map<std::string, std::string>> rows;
  auto split = [](const std::string& s) {
    std::vector<std::string> out;
    std::stringstream ss(s);
    std::string tok;
    while (std::getline(ss, tok, ',')) out.push_back(tok);
    return out;
  };
  if (std::getline(in, line)) cols = split(line);
  while (std::getline(in, line)) {
    const auto v = split(line);
    std::map<std::string, std::string> row;
    for (std::size_t i = 0; i < cols.size() && i < v.size(); ++i) row[cols[i]] = v[i];
    rows.push_back(row);
  }
  return rows;
}

io::Params tiny_params() {
  io::ParamRegistry r;
  r.real("physics.eps", 1.0, 0, 10, "length", "interface width");
  return io::parse_params(r, "", "test");
}

// A small valid trajectory: 4 disc-shaped cells of radius 5 on a 40 x 40 grid.
std::string write_trajectory(const TempDir& tmp, const std::string& name, int n_frames, bool nan_in_last) {
  io::TrajectoryLayout lay;
  lay.grid = {40, 40, 1.0, true};
  lay.n_cells = 4;
  lay.patch_size = 16;
  lay.model = "random";
  lay.energy_terms = {"cahn_hilliard"};
  const auto path = tmp.file(name);
  io::TrajectoryWriter w(path, lay, tiny_params());
  for (int k = 0; k < n_frames; ++k) {
    io::Frame f;
    f.time = k;
    f.step = k;
    f.energy = {{"cahn_hilliard", 1.0}};
    for (int i = 0; i < 4; ++i) {
      io::CellRecord c;
      c.label = i;
      c.patch = {2 + 20 * (i % 2), 2 + 20 * (i / 2), 16, 16};
      for (int b = 0; b < 16; ++b)
        for (int a = 0; a < 16; ++a) c.phi.push_back(float(std::tanh(5.0 - std::hypot(a - 7.5, b - 7.5))));
      c.com = {c.patch.ox + 7.5, c.patch.oy + 7.5};
      c.velocity = {0, 0};
      c.polarity = {1, 0};
      c.orientation = 0;
      if (nan_in_last && k == n_frames - 1 && i == 2) c.phi[40] = std::numeric_limits<float>::quiet_NaN();
      f.cells.push_back(c);
    }
    w.append(f);
  }
  return path;
}

}  // namespace

// ---- configuration (exit 2) ------------------------------------------------

TEST(Errors, MalformedToml) {
  TempDir tmp;
  const auto cfg = write_text(tmp, "bad.toml", "[physics\nCa = 0.1\n");
  expect_failure("run " + cfg + " --out " + tmp.file("out"), 2, {cfg, "malformed TOML"});
}

TEST(Errors, InvalidUtf8InToml) {
  // toml11 3.7 reads out of bounds on invalid UTF-8 in a literal string (found
  // by fuzz_params): such bytes are refused before parsing.
  TempDir tmp;
  const auto cfg = write_text(tmp, "latin1.toml", "[model]\nname = 'caf\xe9'\n");
  expect_failure("run " + cfg + " --out " + tmp.file("out"), 2, {cfg, "line 2", "0xe9 is not valid UTF-8"});
}

TEST(Errors, DeeplyNestedTomlRefused) {
  // 10000 nested arrays overflowed toml11's recursive parser: SIGSEGV (found
  // by fuzz_params). Refused before parsing.
  TempDir tmp;
  const auto cfg =
      write_text(tmp, "deep.toml", "[physics]\nCa = " + std::string(10000, '[') + std::string(10000, ']') + "\n");
  expect_failure("run " + cfg + " --out " + tmp.file("out"), 2, {cfg, "line 2", "nested deeper than 64 levels"});
  // Sweep files go through toml11 too.
  const auto sweep =
      write_text(tmp, "deep_sweep.toml",
                 "base = \"deep.toml\"\nset = " + std::string(10000, '[') + std::string(10000, ']') + "\n");
  expect_failure("sweep " + sweep + " --out " + tmp.file("sw"), 2, {sweep, "line 2", "nested deeper than 64 levels"});
}

TEST(Errors, EmptyArrayInTomlRefused) {
  // `a = []` then `a.b = 1` made toml11 3.7 call back() on the empty array:
  // SIGSEGV (found by fuzz_params). No setting takes an array.
  TempDir tmp;
  const auto cfg = write_text(tmp, "empty.toml", "[physics]\nCa = []\nCa.x = 1\n");
  expect_failure("run " + cfg + " --out " + tmp.file("out"), 2, {cfg, "line 2", "empty array"});
}

TEST(Errors, ConfigIsAFolderOrUnreadable) {
  TempDir tmp;
  expect_failure("run " + tmp.path().string() + " --out " + tmp.file("out"), 2, {tmp.path().string(), "folder"});
  if (::geteuid() != 0) {  // root reads any file
    const auto cfg = write_text(tmp, "locked.toml", kSmall);
    fs::permissions(cfg, fs::perms::none);
    expect_failure("run " + cfg + " --out " + tmp.file("out"), 2, {cfg, "cannot open"});
  }
}

TEST(Errors, MoreCellsThanFit) {
  TempDir tmp;
  const auto cfg = write_text(tmp, "crowd.toml", kSmall);
  expect_failure("run " + cfg + " --set init.n_cells=100 --set init.radius=3 --out " + tmp.file("out"), 2,
                 {"init.n_cells = 100", "do not fit"});
}

TEST(Errors, NanInInitFile) {
  TempDir tmp;
  const auto csv = write_text(tmp, "init.csv", "x,y\n5,5\n12,nan\n");
  const auto cfg = write_text(tmp, "file.toml", kSmall);
  expect_failure("run " + cfg + " --set init.method=file --set init.n_cells=2 --set init.file=" + csv + " --out " +
                     tmp.file("out"),
                 2, {csv + ":3", "'nan' is not a finite number"});
}

// ---- trajectories (exit 3) -------------------------------------------------

TEST(Errors, MissingInputFile) {
  TempDir tmp;
  expect_failure("analyze cells " + tmp.file("nothing.h5") + " --out " + tmp.file("out") + " --no-figures", 3,
                 {tmp.file("nothing.h5"), "does not exist"});
}

TEST(Errors, ForeignHdf5) {
  TempDir tmp;
  const auto path = tmp.file("foreign.h5");
  const hid_t f = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  H5Fclose(f);
  expect_failure("analyze cells " + path + " --out " + tmp.file("out") + " --no-figures", 3,
                 {path, "not a cellfield trajectory"});
}

TEST(Errors, TruncatedTrajectory) {
  TempDir tmp;
  const auto good = write_trajectory(tmp, "good.h5", 3, false);
  std::ifstream in(good, std::ios::binary);
  const std::string data((std::istreambuf_iterator<char>(in)), {});
  for (const double frac : {0.3, 0.9}) {
    const auto cut = tmp.file("cut" + std::to_string(int(frac * 10)) + ".h5");
    std::ofstream(cut, std::ios::binary).write(data.data(), std::streamsize(data.size() * frac));
    expect_failure("analyze cells " + cut + " --out " + tmp.file("out") + " --no-figures", 3, {cut});
  }
}

TEST(Errors, DamagedSuperblockFailsFast) {
  // A bad superblock checksum made the SWMR open retry for minutes (found by
  // fuzz_trajectory); it must fail at once.
  TempDir tmp;
  const auto path = write_trajectory(tmp, "damaged.h5", 1, false);
  {
    std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(44);  // the superblock checksum (version 2/3 superblock: bytes 44..47)
    f.put('\x5a');
  }
  const auto t0 = std::chrono::steady_clock::now();
  expect_failure("analyze cells " + path + " --out " + tmp.file("out") + " --no-figures", 3, {path});
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 10.0);
}

TEST(Errors, NewerTrajectoryFormat) {
  TempDir tmp;
  const auto path = write_trajectory(tmp, "newer.h5", 1, false);
  const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  const hid_t a = H5Aopen(f, "format_version", H5P_DEFAULT);
  const long long v = io::kTrajectoryFormatVersion + 1;
  H5Awrite(a, H5T_NATIVE_LLONG, &v);
  H5Aclose(a);
  H5Fclose(f);
  expect_failure("analyze cells " + path + " --out " + tmp.file("out") + " --no-figures", 3,
                 {path, "format version 3 is newer than this cellfield supports (2)"});
}

TEST(Errors, NanPhaseFieldInTrajectory) {
  TempDir tmp;
  const auto path = write_trajectory(tmp, "nan.h5", 2, true);
  expect_failure("analyze cells " + path + " --out " + tmp.file("cells") + " --no-figures", 3,
                 {path + ": frame 1: cell 2 has a non-finite phi"});
  expect_failure("analyze defects " + path + " --out " + tmp.file("defects") + " --no-figures", 3,
                 {path + ": frame 1: cell 2"});
  // Nothing half-done under the final names.
  EXPECT_FALSE(fs::exists(tmp.file("cells") + "/cells.csv"));
}

// ---- label images (exit 3, or accepted) -------------------------------------

TEST(Errors, EmptyAndSingleLabelImages) {
  TempDir tmp;
  io::write_label_tiff(tmp.file("empty.tif"), {block_grid(2, 2, 6, {0, 0, 0, 0})});
  expect_failure("analyze cells " + tmp.file("empty.tif") + " --out " + tmp.file("o") + " --no-figures", 3,
                 {tmp.file("empty.tif"), "frame 0", "no cells"});
  io::write_label_tiff(tmp.file("one.tif"), {block_grid(2, 2, 6, {0, 7, 0, 0})});
  expect_failure("analyze cells " + tmp.file("one.tif") + " --out " + tmp.file("o") + " --no-figures", 3,
                 {tmp.file("one.tif"), "single label (7)"});
}

TEST(Errors, NonContiguousLabelsAreAnalysedLikeContiguousOnes) {
  TempDir tmp;
  const std::vector<std::uint32_t> sparse = {2, 17, 1000, 4096, 99999, 123456, 7000000, 2000000000, 2147483647};
  const std::vector<std::uint32_t> dense = {1, 2, 3, 4, 5, 6, 7, 8, 9};
  io::write_label_tiff(tmp.file("sparse.tif"), {block_grid(3, 3, 9, sparse)});
  io::write_label_tiff(tmp.file("dense.tif"), {block_grid(3, 3, 9, dense)});
  for (const char* n : {"sparse", "dense"}) {
    const auto r = run(std::string("analyze cells ") + tmp.file(std::string(n) + ".tif") + " --out " + tmp.file(n) +
                       " --no-figures");
    ASSERT_EQ(r.code, 0) << r.output;
  }
  const auto a = read_csv(tmp.file("sparse") + "/cells.csv");
  const auto b = read_csv(tmp.file("dense") + "/cells.csv");
  ASSERT_EQ(a.size(), 9u);
  ASSERT_EQ(b.size(), 9u);
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].at("label"), std::to_string(sparse[i]));
    for (const auto& [col, val] : b[i]) {
      if (col == "label" || col == "track") continue;
      EXPECT_EQ(a[i].at(col), val) << "row " << i << " column " << col;
    }
    // A 9 x 9 block: its phi = 0 contour cuts each corner by 1/8 pixel.
    EXPECT_NEAR(std::stod(a[i].at("area")), 81.0, 0.6);
  }
}

TEST(Errors, LabelAboveIntRangeRefused) {
  TempDir tmp;
  io::write_label_tiff(tmp.file("huge.tif"), {block_grid(2, 1, 6, {3, 3000000000u})});
  expect_failure("analyze cells " + tmp.file("huge.tif") + " --out " + tmp.file("o") + " --no-figures", 3,
                 {tmp.file("huge.tif"), "label 3000000000"});
}

TEST(Errors, SixtyFourBitAndFloatLabels) {
  TempDir tmp;
  const io::LabelImage img = block_grid(2, 2, 8, {1, 2, 3, 40});
  std::vector<std::uint64_t> u64(img.labels.begin(), img.labels.end());
  std::vector<double> f64(img.labels.begin(), img.labels.end());
  std::vector<float> f32(img.labels.begin(), img.labels.end());
  write_raw_tiff(tmp.file("u64.tif"), img.nx, img.ny, u64, SAMPLEFORMAT_UINT);
  write_raw_tiff(tmp.file("f64.tif"), img.nx, img.ny, f64, SAMPLEFORMAT_IEEEFP);
  write_raw_tiff(tmp.file("f32.tif"), img.nx, img.ny, f32, SAMPLEFORMAT_IEEEFP);
  for (const char* n : {"u64", "f64", "f32"}) {
    const auto r = run(std::string("analyze cells ") + tmp.file(std::string(n) + ".tif") + " --out " + tmp.file(n) +
                       " --no-figures");
    ASSERT_EQ(r.code, 0) << n << ": " << r.output;
    EXPECT_EQ(read_csv(tmp.file(n) + "/cells.csv").size(), 4u) << n;
  }
  u64[20] = std::uint64_t(1) << 40;  // does not fit 32 bits
  write_raw_tiff(tmp.file("u64big.tif"), img.nx, img.ny, u64, SAMPLEFORMAT_UINT);
  expect_failure("analyze cells " + tmp.file("u64big.tif") + " --out " + tmp.file("o") + " --no-figures", 3,
                 {tmp.file("u64big.tif"), "1099511627776 is not a label"});
  f32[20] = std::numeric_limits<float>::quiet_NaN();
  write_raw_tiff(tmp.file("f32nan.tif"), img.nx, img.ny, f32, SAMPLEFORMAT_IEEEFP);
  expect_failure("analyze cells " + tmp.file("f32nan.tif") + " --out " + tmp.file("o") + " --no-figures", 3,
                 {tmp.file("f32nan.tif"), "pixel value nan is not a label"});
}

// A compact HDF5 dataset (stored in its object header) whose header says it
// holds 8 bytes for 16 x 16 one-byte pixels: libhdf5 1.10.8 read the 248
// missing bytes from past its own buffer, and the labels were analysed
// (found by fuzz_label_hdf5). Refused before reading.
TEST(Errors, CompactHdf5DatasetShorterThanItsSize) {
  TempDir tmp;
  const std::string path = tmp.file("compact.h5");
  std::vector<std::uint8_t> px(16 * 16);
  for (int y = 0; y < 16; ++y)
    for (int x = 0; x < 16; ++x) px[std::size_t(y) * 16 + x] = std::uint8_t(1 + (x >= 8) + 2 * (y >= 8));
  const hsize_t dims[2] = {16, 16};
  const hid_t f = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  const hid_t s = H5Screate_simple(2, dims, nullptr);
  const hid_t p = H5Pcreate(H5P_DATASET_CREATE);
  H5Pset_layout(p, H5D_COMPACT);
  const hid_t d = H5Dcreate2(f, "/labels", H5T_STD_U8LE, s, H5P_DEFAULT, p, H5P_DEFAULT);
  H5Dwrite(d, H5T_NATIVE_UINT8, H5S_ALL, H5S_ALL, H5P_DEFAULT, px.data());
  H5Dclose(d);
  H5Pclose(p);
  H5Sclose(s);
  H5Fclose(f);
  // The intact file is analysed (4 cells).
  const auto ok = run("analyze cells " + path + ":/labels --out " + tmp.file("ok") + " --no-figures");
  ASSERT_EQ(ok.code, 0) << ok.output;
  EXPECT_EQ(read_csv(tmp.file("ok") + "/cells.csv").size(), 4u);
  // The layout message holds the compact size (2 bytes, little-endian) right
  // before the raw data: make it 8.
  std::fstream io(path, std::ios::in | std::ios::out | std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(io)), std::istreambuf_iterator<char>());
  const auto pos = bytes.find(std::string(px.begin(), px.end()));
  ASSERT_NE(pos, std::string::npos);
  ASSERT_GE(pos, 2u);
  ASSERT_EQ(bytes.substr(pos - 2, 2), std::string("\x00\x01", 2));  // 256
  io.seekp(std::streamoff(pos - 2));
  io.put('\x08');
  io.put('\0');
  io.close();
  expect_failure("analyze cells " + path + ":/labels --out " + tmp.file("o") + " --no-figures", 3,
                 {path, "fewer bytes than its size needs"});
}

TEST(Errors, FramesOfDifferentSizes) {
  TempDir tmp;
  fs::create_directories(tmp.file("movie"));
  io::write_label_png(tmp.file("movie/t1.png"), block_grid(2, 2, 6, {1, 2, 3, 4}), 8);
  io::write_label_png(tmp.file("movie/t2.png"), block_grid(3, 2, 6, {1, 2, 3, 4, 5, 6}), 8);
  expect_failure("analyze cells " + tmp.file("movie") + " --out " + tmp.file("o") + " --no-figures", 3,
                 {"different sizes", "t2.png", "22x15", "15x15"});
}

TEST(Errors, InteractionNeighboursNeedTheRunsEps) {
  TempDir tmp;
  io::write_label_png(tmp.file("cells.png"), block_grid(2, 2, 6, {1, 2, 3, 4}), 8);
  expect_failure(
      "analyze cells " + tmp.file("cells.png") + " --out " + tmp.file("o") + " --no-figures --neighbours interaction",
      3, {"cells.png", "frame 0", "the interaction neighbour relation needs the run's physics.eps"});
  for (const std::string v : {"1.5", "0", "1", "x"}) {
    const Result r = run("analyze cells " + tmp.file("cells.png") + " --out " + tmp.file("o") +
                         " --no-figures --min-interaction " + v);
    EXPECT_EQ(r.code, 2) << r.output;
    EXPECT_NE(r.output.find("--min-interaction: must be a number strictly between 0 and 1, got '" + v + "'"),
              std::string::npos)
        << r.output;
  }
}

TEST(Errors, OnePixelCellIsKept) {
  TempDir tmp;
  io::LabelImage img = block_grid(2, 2, 8, {1, 2, 3, 4});
  img.labels[std::size_t(9) * img.nx + 9] = 77;  // the gap crossing
  io::write_label_tiff(tmp.file("dot.tif"), {img});
  const auto r = run("analyze cells " + tmp.file("dot.tif") + " --out " + tmp.file("o") + " --no-figures");
  ASSERT_EQ(r.code, 0) << r.output;
  const auto rows = read_csv(tmp.file("o") + "/cells.csv");
  ASSERT_EQ(rows.size(), 5u);
  EXPECT_EQ(rows[4].at("label"), "77");
  const double area = std::stod(rows[4].at("area"));
  EXPECT_GT(area, 0.0);
  EXPECT_LE(area, 1.0);  // the contour of one pixel is the diamond of area 1/2
  EXPECT_NEAR(std::stod(rows[4].at("x")), 9.0, 1e-9);
  EXPECT_NEAR(std::stod(rows[4].at("y")), 9.0, 1e-9);
}

TEST(Errors, HugeImageRefusedFromItsHeader) {
  // 20000 x 20000 pixels, 1 bit, deflate: a 50 kB file that would need
  // gigabytes once decoded. Refused before any pixel is read.
  TempDir tmp;
  const auto path = tmp.file("huge.tif");
  {
    TIFF* t = TIFFOpen(path.c_str(), "w");
    ASSERT_NE(t, nullptr);
    const std::uint32_t n = 20000;
    TIFFSetField(t, TIFFTAG_IMAGEWIDTH, n);
    TIFFSetField(t, TIFFTAG_IMAGELENGTH, n);
    TIFFSetField(t, TIFFTAG_BITSPERSAMPLE, 1);
    TIFFSetField(t, TIFFTAG_SAMPLESPERPIXEL, 1);
    TIFFSetField(t, TIFFTAG_PHOTOMETRIC, PHOTOMETRIC_MINISBLACK);
    TIFFSetField(t, TIFFTAG_PLANARCONFIG, PLANARCONFIG_CONTIG);
    TIFFSetField(t, TIFFTAG_COMPRESSION, COMPRESSION_ADOBE_DEFLATE);
    TIFFSetField(t, TIFFTAG_ROWSPERSTRIP, std::uint32_t(1024));
    std::vector<unsigned char> row(n / 8, 0);
    for (std::uint32_t y = 0; y < n; ++y) ASSERT_GE(TIFFWriteScanline(t, row.data(), y, 0), 0);
    TIFFClose(t);
  }
  ASSERT_LT(fs::file_size(path), 2u << 20);
  expect_failure("analyze cells " + path + " --out " + tmp.file("o") + " --no-figures", 3,
                 {path, "20000 x 20000 pixels", "exceed the limit of 67108864 pixels", "GiB", "--max-pixels"});
  // The limit is an option: a lower one refuses a small image, which is read by default.
  io::write_label_tiff(tmp.file("small.tif"), {block_grid(2, 2, 8, {1, 2, 3, 4})});
  expect_failure(
      "analyze cells " + tmp.file("small.tif") + " --max-pixels 100 --out " + tmp.file("o") + " --no-figures", 3,
      {"19 x 19 pixels", "limit of 100 pixels"});
  EXPECT_EQ(run("analyze cells " + tmp.file("small.tif") + " --out " + tmp.file("o") + " --no-figures").code, 0);
}

// ---- runtime (exit 4) ------------------------------------------------------

TEST(Errors, BlowUpExitsWithCode4AndKeepsFrames) {
  TempDir tmp;
  // The stabilized scheme without stabilisation, a long step and a stiff
  // interaction: unstable at step 1.
  const auto cfg = write_text(tmp, "unstable.toml", kSmall);
  const auto r = run("run " + cfg +
                     " --set numerics.scheme='\"stabilized\"' --set numerics.stabilization=0 --set numerics.tau=0.01 "
                     "--set physics.In=0.008"
                     " --set run.t_end=5 --set output.dt=0.01 --set output.checkpoint_dt=0 -q --threads 1 --out " +
                     tmp.file("out"));
  EXPECT_EQ(r.code, 4) << r.output;
  EXPECT_NE(r.output.find("blow-up at step"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("in cell"), std::string::npos) << r.output;
  io::TrajectoryReader traj(tmp.file("out") + "/trajectory.h5");
  ASSERT_GE(traj.n_frames(), 2);  // frames 0 and 1, written before the failing step
  for (int k = 0; k < traj.n_frames(); ++k) EXPECT_NO_THROW(traj.read(k)) << "frame " << k;
}

// ---- one writer per folder, full disks (docs/errors.md, "Reliability") -----

namespace {

// Starts `cellfield ARGS...` in the background (output discarded).
pid_t spawn_cellfield(const std::vector<std::string>& args) {
  const pid_t pid = fork();
  if (pid == 0) {
    freopen("/dev/null", "w", stdout);
    freopen("/dev/null", "w", stderr);
    std::vector<char*> argv = {const_cast<char*>(CELLFIELD_EXE)};
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    execv(CELLFIELD_EXE, argv.data());
    _exit(127);
  }
  return pid;
}

// Waits (at most 60 s) until DIR/.cellfield.lock names `pid`.
bool wait_for_lock(const std::string& dir, pid_t pid) {
  const auto start = std::chrono::steady_clock::now();
  while (std::chrono::steady_clock::now() - start < std::chrono::seconds(60)) {
    std::ifstream in(dir + "/.cellfield.lock");
    long holder = 0;
    if (in >> holder && holder == pid) return true;
    if (waitpid(pid, nullptr, WNOHANG) != 0) return false;  // it ended
    usleep(20000);
  }
  return false;
}

// Files in `dir` (recursively) whose name contains ".tmp".
std::vector<std::string> temporaries(const std::string& dir) {
  std::vector<std::string> out;
  std::error_code ec;
  for (const auto& e : fs::recursive_directory_iterator(dir, ec))
    if (e.path().filename().string().find(".tmp") != std::string::npos) out.push_back(e.path().string());
  return out;
}

// A small tmpfs of `kib` KiB, mounted for the lifetime of the object when the
// test runs as root in a mount namespace that allows it; else ok() is false.
class SmallTmpfs {
 public:
  SmallTmpfs(const TempDir& tmp, int kib) : dir_(tmp.file("tmpfs")) {
    fs::create_directories(dir_);
    const std::string cmd = "mount -t tmpfs -o size=" + std::to_string(kib) + "k tmpfs " + dir_ + " 2>/dev/null";
    ok_ = ::geteuid() == 0 && std::system(cmd.c_str()) == 0;
  }
  ~SmallTmpfs() {
    if (ok_) std::system(("umount " + dir_).c_str());
  }
  bool ok() const { return ok_; }
  std::string file(const std::string& name) const { return dir_ + "/" + name; }

 private:
  std::string dir_;
  bool ok_ = false;
};

// `cellfield ARGS` with writes limited to `kib` KiB per file (RLIMIT_FSIZE,
// SIGXFSZ ignored: a write beyond the limit fails with EFBIG, "File too
// large"): a full disk by fault injection, for machines where mounting a
// small file system is not allowed.
Result run_with_file_limit(const std::string& args, int kib) {
  // dash's ulimit -f counts 512-byte blocks.
  return test::run_command("sh -c \"trap '' XFSZ; ulimit -f " + std::to_string(2 * kib) + "; exec " +
                           std::string(CELLFIELD_EXE) + " " + args + "\"");
}

}  // namespace

TEST(Errors, SecondWriterRefusedNamingFolderAndPid) {
  TempDir tmp;
  const auto cfg = write_text(tmp, "long.toml", kSmall);
  const std::string out = tmp.file("out");
  const pid_t first = spawn_cellfield({"run", cfg, "--set", "run.t_end=1000", "--set", "output.checkpoint_dt=0.05",
                                       "-q", "--threads", "1", "--out", out});
  ASSERT_GT(first, 0);
  ASSERT_TRUE(wait_for_lock(out, first)) << "the first run never took the lock";
  const std::string pid = "pid " + std::to_string(first);
  // A fresh run, --force, --resume and a sweep into the same folder: refused.
  for (const std::string extra : {"", " --force", " --resume"})
    expect_failure("run " + cfg + " -q --out " + out + extra, 2, {"output folder '" + out + "'", "in use", pid});
  const auto sweep =
      write_text(tmp, "sweep.toml", "base = \"long.toml\"\n[[axis]]\nkey = \"physics.v0\"\nvalues = [0.5]\n");
  const pid_t sweeper = spawn_cellfield({"sweep", sweep, "--out", tmp.file("sw"), "--no-figures", "--no-analysis"});
  ASSERT_TRUE(wait_for_lock(tmp.file("sw"), sweeper));
  expect_failure("sweep " + sweep + " --out " + tmp.file("sw"), 2,
                 {"output folder '" + tmp.file("sw") + "'", "cellfield sweep (pid " + std::to_string(sweeper)});
  kill(sweeper, SIGTERM);
  waitpid(sweeper, nullptr, 0);

  // The trajectory of the first run is untouched by the refused writers.
  // SIGKILL: the kernel drops the lock with the process, so --resume runs.
  for (int i = 0; i < 3000 && !fs::exists(out + "/checkpoint.h5"); ++i) usleep(20000);
  ASSERT_TRUE(fs::exists(out + "/checkpoint.h5")) << "no checkpoint within 60 s";
  kill(first, SIGKILL);
  waitpid(first, nullptr, 0);
  EXPECT_TRUE(fs::exists(out + "/.cellfield.lock"));  // the file stays; the lock is gone
  const auto r = run("run " + cfg +
                     " --set run.t_end=1000 --set output.checkpoint_dt=0.05 -q --threads 1"
                     " --stop-after-steps 20 --resume --out " +
                     out);
  EXPECT_EQ(r.code, 0) << r.output;
  io::TrajectoryReader traj(out + "/trajectory.h5");
  ASSERT_GE(traj.n_frames(), 1);
  for (int k = 0; k < traj.n_frames(); ++k) EXPECT_NO_THROW(traj.read(k)) << "frame " << k;
}

TEST(Errors, FullDiskStopsTheRunWithExitCode4) {
  TempDir tmp;
  const auto cfg = write_text(tmp, "small.toml", kSmall);
  // Full level sets, so that the frames are large (compact ones are a tenth).
  const std::string full = " --set output.level_sets='\"full\"'";
  const std::string args = " --set run.t_end=2 --set output.dt=0.1 -q --threads 1" + full;
  // The trajectory fills the disk (1 MiB tmpfs; a frame is about 90 KB).
  SmallTmpfs disk(tmp, 1024);
  if (disk.ok()) {
    const Result r = run("run " + cfg + args + " --out " + disk.file("run"));
    EXPECT_EQ(r.code, 4) << r.output;
    EXPECT_NE(r.output.find(disk.file("run/trajectory.h5") + ": cannot write frame"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("No space left on device"), std::string::npos) << r.output;
    EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;  // no HDF5 diagnostics
    EXPECT_EQ(temporaries(disk.file("run")), std::vector<std::string>{});
    // Every frame written before the disk filled is readable.
    io::TrajectoryReader traj(disk.file("run/trajectory.h5"));
    EXPECT_GE(traj.n_frames(), 2);
    for (int k = 0; k < traj.n_frames(); ++k) EXPECT_NO_THROW(traj.read(k)) << "frame " << k;
  } else {
    std::cerr << "(no tmpfs: mounting is not allowed here; the file-size limit below stands in)\n";
  }
  // The same by fault injection: the trajectory (600 KiB) ...
  {
    const Result r = run_with_file_limit("run " + cfg + args + " --out " + tmp.file("lim"), 600);
    EXPECT_EQ(r.code, 4) << r.output;
    EXPECT_NE(r.output.find(tmp.file("lim/trajectory.h5") + ": cannot write frame"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("File too large"), std::string::npos) << r.output;
    EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
    io::TrajectoryReader traj(tmp.file("lim/trajectory.h5"));
    EXPECT_GE(traj.n_frames(), 2);
    for (int k = 0; k < traj.n_frames(); ++k) EXPECT_NO_THROW(traj.read(k)) << "frame " << k;
    EXPECT_NE(r.output.find(std::to_string(traj.n_frames()) + " complete frames stay readable"), std::string::npos)
        << r.output;
  }
  // ... and the checkpoint (9 cells x 64^2 doubles = 295 KB > 200 KiB; no
  // frames, so that the trajectory fits): no checkpoint.h5.tmp left behind.
  {
    const Result r = run_with_file_limit(
        "run " + cfg + " --set run.t_end=0.02 --set output.dt=0 -q --threads 1 --out " + tmp.file("cp"), 200);
    EXPECT_EQ(r.code, 4) << r.output;
    EXPECT_NE(r.output.find(tmp.file("cp/checkpoint.h5") + ": cannot write dataset"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("File too large"), std::string::npos) << r.output;
    EXPECT_EQ(temporaries(tmp.file("cp")), std::vector<std::string>{});
    EXPECT_FALSE(fs::exists(tmp.file("cp/checkpoint.h5")));
  }
  // ... and --resume, whose copy of the trajectory fails: no copy left, the
  // trajectory and the checkpoint unchanged, so a later --resume works.
  {
    const std::string rs = tmp.file("rs");
    ASSERT_EQ(run("run " + cfg + " --set run.t_end=0.04 --set output.dt=0.01 -q --threads 1 --out " + rs + full).code,
              0);
    const auto size = fs::file_size(rs + "/trajectory.h5");
    const Result r = run_with_file_limit("run " + cfg +
                                             " --set run.t_end=0.08 --set output.dt=0.01 -q --threads 1 "
                                             "--resume --out " +
                                             rs + full,
                                         100);
    EXPECT_EQ(r.code, 4) << r.output;
    EXPECT_NE(r.output.find("--resume: copying the first 5 frames of " + rs + "/trajectory.h5 failed"),
              std::string::npos)
        << r.output;
    EXPECT_FALSE(fs::exists(rs + "/trajectory.h5.resume"));
    EXPECT_EQ(fs::file_size(rs + "/trajectory.h5"), size);
    const Result again =
        run("run " + cfg + " --set run.t_end=0.08 --set output.dt=0.01 -q --threads 1 --resume --out " + rs);
    EXPECT_EQ(again.code, 0) << again.output;
    EXPECT_EQ(io::TrajectoryReader(rs + "/trajectory.h5").n_frames(), 9);
  }
}

TEST(Errors, FullDiskLeavesNoAnalysisTableAndNoVtkLog) {
  TempDir tmp;
  const auto traj = write_trajectory(tmp, "t.h5", 3, false);
  // cells.csv etc. are a few KiB each; 4 KiB per file fails on contours.csv.
  for (const std::string cmd : {"analyze cells", "analyze defects"}) {
    const std::string out = tmp.file(cmd.substr(8));
    const Result r = run_with_file_limit(cmd + " " + traj + " --no-figures -q --out " + out, 4);
    EXPECT_EQ(r.code, 4) << cmd << "\n" << r.output;
    EXPECT_NE(r.output.find(out + "/"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find(": cannot write: File too large"), std::string::npos) << r.output;
    EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
    // No table at all, complete or not, and no temporary.
    EXPECT_EQ(std::distance(fs::directory_iterator(out), fs::directory_iterator()), 0) << cmd;
  }
  // export-vtk: one line, none of VTK's own (coloured) log.
  const Result v = run_with_file_limit("export-vtk " + traj + " --out " + tmp.file("vtk"), 4);
  EXPECT_EQ(v.code, 4) << v.output;
  // (The first file of frame 0 above 4 KiB: which one depends on how well its
  // arrays compress.)
  EXPECT_NE(v.output.find("cellfield: error: " + tmp.file("vtk/frames/")), std::string::npos) << v.output;
  EXPECT_NE(v.output.find("_00000.vt"), std::string::npos) << v.output;
  EXPECT_NE(v.output.find(": cannot write: File too large"), std::string::npos) << v.output;
  EXPECT_EQ(std::count(v.output.begin(), v.output.end(), '\n'), 1) << v.output;
  EXPECT_EQ(v.output.find("\x1b["), std::string::npos) << v.output;
  EXPECT_EQ(temporaries(tmp.file("vtk")), std::vector<std::string>{});
  // With room, the same commands succeed and write every table.
  const Result ok = run("analyze cells " + traj + " --no-figures -q --out " + tmp.file("ok"));
  EXPECT_EQ(ok.code, 0) << ok.output;
  EXPECT_EQ(ok.output, "");  // -q: nothing on stdout or stderr
  for (const char* f : {"cells.csv", "vertices.csv", "msd.csv", "tracks.csv", "contours.csv", "summary.json"})
    EXPECT_TRUE(fs::exists(tmp.file("ok/") + f)) << f;
}

// ---- memory up front, small ones -------------------------------------------

namespace {

// Runs cellfield with `args` (a vector, no shell) and returns its exit code,
// combined output and peak resident memory in bytes (wait4).
struct Measured {
  int code = -1;
  std::string output;
  double max_rss_bytes = 0;
};
Measured run_measured(const std::vector<std::string>& args, const TempDir& tmp) {
  const std::string log = tmp.file("measured.log");
  const pid_t pid = fork();
  if (pid == 0) {
    freopen(log.c_str(), "w", stdout);
    dup2(fileno(stdout), 2);
    std::vector<char*> argv = {const_cast<char*>(CELLFIELD_EXE)};
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    execv(CELLFIELD_EXE, argv.data());
    _exit(127);
  }
  int st = 0;
  struct rusage ru {};
  wait4(pid, &st, 0, &ru);
  Measured m;
  m.code = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  std::ifstream in(log);
  m.output.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  m.max_rss_bytes = double(ru.ru_maxrss) * 1024;
  return m;
}

// "memory about 61 MiB (...": the estimate printed by `run`, in bytes.
double printed_estimate(const std::string& out) {
  const auto p = out.find("memory about ");
  if (p == std::string::npos) return -1;
  std::istringstream is(out.substr(p + 13));
  double x = 0;
  std::string unit;
  is >> x >> unit;
  const double scale = unit == "KiB" ? 1024.0 : unit == "MiB" ? 1048576.0 : unit == "GiB" ? 1073741824.0 : 1.0;
  return x * scale;
}

}  // namespace

TEST(Errors, MemoryEstimateMatchesPeakAndRefusesTooLargeRuns) {
  TempDir tmp;
  // Printed before the run; within 15 % of the measured peak (measured: 134
  // MiB estimated, 135 MiB peak for these 100 cells of 64^2 points).
  const Measured m = run_measured({"run",
                                   "--set",
                                   "domain.lx=30",
                                   "--set",
                                   "domain.ly=30",
                                   "--set",
                                   "numerics.patch_size=64",
                                   "--set",
                                   "init.n_cells=100",
                                   "--set",
                                   "init.radius=1.2",
                                   "--set",
                                   "init.packing=0.3",
                                   "--set",
                                   "init.relax_time=0",
                                   "--set",
                                   "run.t_end=0.002",
                                   "--set",
                                   "output.dt=0.001",
                                   "--threads",
                                   "1",
                                   "--out",
                                   tmp.file("m")},
                                  tmp);
  ASSERT_EQ(m.code, 0) << m.output;
  const double est = printed_estimate(m.output);
  ASSERT_GT(est, 0) << m.output;
  EXPECT_NEAR(est / m.max_rss_bytes, 1.0, 0.15) << "estimate " << est << " B, peak " << m.max_rss_bytes << " B";
  // Above --max-memory: refused, naming the estimate, before allocating.
  expect_failure("run --set init.n_cells=1000 --max-memory 500M --out " + tmp.file("big"), 2,
                 {"the run needs about 5.9 GiB", "1000 cells of 160 x 160 points", "more than 500 MiB (--max-memory)"});
  expect_failure("run --max-memory 12X --out " + tmp.file("big"), 2, {"--max-memory '12X'"});
  expect_failure("run --set init.radius=0.5 --out " + tmp.file("big"), 2,
                 {"init.radius = 0.5 is below 1.05 (7 x physics.eps)"});
  // 1e6 cells (the largest init.n_cells) of 64^2 points in a 4000 x 4000 box:
  // over 900 GiB with the implicit scheme's arrays (and the multigrid's), refused at once.
  const Measured huge = run_measured({"run", "--set", "init.n_cells=1000000", "--set", "domain.lx=4000", "--set",
                                      "domain.ly=4000", "--set", "numerics.patch_size=64", "--out", tmp.file("huge")},
                                     tmp);
  EXPECT_EQ(huge.code, 2) << huge.output;
  EXPECT_NE(huge.output.find("the run needs about"), std::string::npos) << huge.output;
  EXPECT_NE(huge.output.find("(1000000 cells of 64 x 64 points: 926 GiB;"), std::string::npos) << huge.output;
  EXPECT_LT(huge.max_rss_bytes, 200e6) << "allocated before refusing";
  EXPECT_FALSE(fs::exists(tmp.file("huge/trajectory.h5")));
}

TEST(Errors, CellsTooSmallForTheBoxRefusedBeforeAllocation) {
  TempDir tmp;
  // 20000 cells at packing 0.9 in the default 100 x 100 box: discs of radius
  // 0.38 (2.5 eps). Refused in well under a second, without allocating.
  const Measured m = run_measured({"run", "--set", "init.n_cells=20000", "--out", tmp.file("crowd")}, tmp);
  EXPECT_EQ(m.code, 2) << m.output;
  EXPECT_NE(m.output.find("init.n_cells = 20000 cells at init.packing = 0.9 start as discs of radius 0.378, below "
                          "1.05 (7 x physics.eps)"),
            std::string::npos)
      << m.output;
  EXPECT_LT(m.max_rss_bytes, 200e6);
}

TEST(Errors, UnknownKeysGetADidYouMeanHint) {
  TempDir tmp;
  expect_failure("run --set physics.Caa=1 --out " + tmp.file("o"), 2,
                 {"unknown key 'physics.Caa' (did you mean 'physics.Ca'?)"});
  expect_failure("run --set physics.vo=1 --out " + tmp.file("o"), 2, {"(did you mean 'physics.v0'?)"});
  expect_failure("run --set numerics.Ca=1 --out " + tmp.file("o"), 2, {"(did you mean 'physics.Ca'?)"});
  const auto cfg = write_text(tmp, "typo.toml", "[init]\nncells = 4\n");
  expect_failure("run " + cfg + " --out " + tmp.file("o"), 2,
                 {cfg, "unknown key 'init.ncells' (did you mean 'init.n_cells'?)"});
  expect_failure("run --set foo.bar=1 --out " + tmp.file("o"), 2,
                 {"unknown key 'foo.bar' (see `cellfield run --help-params`)"});
}

// Keys that do nothing in this run (another model's, another scheme's, a
// retired one) are named in a warning; with --strict they are an error, given
// before anything is written.
TEST(Errors, UnusedKeysWarnAndStrictRefuses) {
  TempDir tmp;
  const auto cfg = write_text(tmp, "small.toml", std::string(kSmall) + "[polar]\nPa = 2.0\n");
  const std::string boundary = " --set domain.boundary=periodic";
  // The file's keys first, then the --set ones in their order.
  expect_failure(
      "run " + cfg + boundary + " --strict --set numerics.krylov_tol=1e-6 -q --threads 1 --out " + tmp.file("s"), 2,
      {cfg + ": 3 keys are not used (--strict): 'polar.Pa' (it applies only when model.name is \"polar\" "
             "(it is \"random\")); 'domain.boundary' (the box is always periodic",
       "; 'numerics.krylov_tol' (it applies only when numerics.scheme is \"linearized\" (it is "
       "\"implicit\"))"});
  EXPECT_FALSE(fs::exists(tmp.file("s")));
  const Result r = run("run " + cfg + boundary + " -q --threads 1 --out " + tmp.file("o"));
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("cellfield: warning: " + cfg +
                          ": key 'polar.Pa' is not used: it applies only when "
                          "model.name is \"polar\" (it is \"random\")"),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("cellfield: warning: --set domain.boundary: key 'domain.boundary' is not used: the box "
                          "is always periodic"),
            std::string::npos)
      << r.output;
  // The same keys where they apply: no warning.
  const Result q = run("run " + cfg + boundary + " --set model.name=polar -q --threads 1 --out " + tmp.file("p"));
  EXPECT_EQ(q.code, 0) << q.output;
  EXPECT_EQ(q.output.find("'polar.Pa' is not used"), std::string::npos) << q.output;
  EXPECT_NE(q.output.find("'domain.boundary' is not used"), std::string::npos) << q.output;
}

TEST(Errors, NanAndInfInAnySpellingAreNotFinite) {
  TempDir tmp;
  for (const char* v : {"NaN", "nan", "NAN", "-Inf", "INF", "infinity"})
    expect_failure(std::string("run --set physics.v0=") + v + " --out " + tmp.file("o"), 2,
                   {"key 'physics.v0' is not a finite number"});
}

TEST(Errors, FrameSelectionOutsideTheInputIsRefused) {
  TempDir tmp;
  const auto traj = write_trajectory(tmp, "t.h5", 2, false);
  const std::string base = "analyze cells " + traj + " --out " + tmp.file("o") + " ";
  expect_failure(base + "--first-frame 2", 2, {"--first-frame 2: ", "has 2 frames (0 to 1)"});
  expect_failure(base + "--last-frame 5", 2, {"--last-frame 5: ", "has 2 frames (0 to 1)"});
  expect_failure(base + "--first-frame 1 --last-frame 0", 2, {"--last-frame 0 is before --first-frame 1"});
  expect_failure("analyze flow " + traj + " --out " + tmp.file("o") + " --first-frame 3", 2, {"--first-frame 3: "});
  EXPECT_FALSE(std::filesystem::exists(tmp.file("o") + "/summary.json"));
}

TEST(Errors, NumericOptionBoundsArePlain) {
  TempDir tmp;
  const auto traj = write_trajectory(tmp, "t.h5", 2, false);
  for (const std::string opt : {"--pixel-size -1", "--pixel-size 0", "--frame-interval -2", "--every 0"}) {
    const Result r = run("analyze cells " + traj + " --out " + tmp.file("o") + " " + opt);
    EXPECT_EQ(r.code, 2) << r.output;
    const std::string name = opt.substr(0, opt.find(' '));
    EXPECT_NE(r.output.find(name + ": must be a positive number, got " + opt.substr(opt.find(' ') + 1)),
              std::string::npos)
        << r.output;
    // No DBL_MAX printed in full (310 digits before).
    EXPECT_FALSE(std::regex_search(r.output, std::regex("[0-9]{20}"))) << r.output;
  }
  const Result r = run("analyze cells " + traj + " --out " + tmp.file("o") + " --max-gap -1");
  EXPECT_NE(r.output.find("--max-gap: must be a non-negative number, got -1"), std::string::npos) << r.output;
}

TEST(Errors, OutputDtZeroWarnsThatNoFramesWillBeWritten) {
  TempDir tmp;
  const auto cfg = write_text(tmp, "small.toml", kSmall);
  const Result r = run("run " + cfg + " --set output.dt=0 -q --threads 1 --out " + tmp.file("o"));
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("warning: output.dt = 0: no frames will be written, only checkpoints"), std::string::npos)
      << r.output;
  EXPECT_EQ(io::TrajectoryReader(tmp.file("o/trajectory.h5")).n_frames(), 0);
  EXPECT_TRUE(fs::exists(tmp.file("o/checkpoint.h5")));
}

TEST(Errors, RelaxationShowsProgressAndFrameZeroVelocitiesAreUnknown) {
  TempDir tmp;
  const auto cfg = write_text(tmp, "small.toml", kSmall);
  const Result r =
      run("run " + cfg + " --set init.relax_time=0.01 --set run.t_end=0.02 --threads 1 --out " + tmp.file("o"));
  ASSERT_EQ(r.code, 0) << r.output;
  // The implicit scheme's relaxation reports the relaxed time.
  EXPECT_NE(r.output.find("relax t = 0.01    /0.01   (init.relax_time, passive, before t = 0)"), std::string::npos)
      << r.output;
  // Frame 0 has no previous step: NaN velocities in the trajectory, as in cells.csv.
  io::TrajectoryReader traj(tmp.file("o/trajectory.h5"));
  ASSERT_EQ(traj.n_frames(), 3);
  for (const auto& c : traj.read(0).cells) EXPECT_TRUE(std::isnan(c.velocity[0]) && std::isnan(c.velocity[1]));
  for (const auto& c : traj.read(1).cells) EXPECT_TRUE(std::isfinite(c.velocity[0]) && std::isfinite(c.velocity[1]));
  const Result a = run("analyze cells " + tmp.file("o/trajectory.h5") + " --no-figures -q --out " + tmp.file("a"));
  ASSERT_EQ(a.code, 0) << a.output;
  int frame0 = 0;
  for (const auto& row : read_csv(tmp.file("a/cells.csv")))
    if (row.at("frame") == "0") {
      ++frame0;
      EXPECT_EQ(row.at("vx"), "nan");
    }
  EXPECT_EQ(frame0, 9);
}

// ---- director fields from images (docs/image-orientation.md) ---------------

namespace {

// A 64 x 48 float image with value f(x, y), as a TIFF.
std::string write_float_tiff(const TempDir& tmp, const std::string& name, const std::function<double(int, int)>& f,
                             int nx = 64, int ny = 48) {
  std::vector<double> v(std::size_t(nx) * ny);
  for (int y = 0; y < ny; ++y)
    for (int x = 0; x < nx; ++x) v[std::size_t(y) * nx + x] = f(x, y);
  const auto path = tmp.file(name);
  io::write_tiff_stack(path, nx, ny, {v}, io::TiffSample::f64);
  return path;
}

}  // namespace

TEST(Errors, ImageOrientationBadInput) {
  TempDir tmp;
  const std::string out = " --no-figures -q --out " + tmp.file("o");
  const auto grey = write_float_tiff(tmp, "grey.tif", [](int x, int y) { return std::sin(0.4 * x + 0.1 * y); });
  const auto rad = write_float_tiff(tmp, "rad.tif", [](int x, int) { return 0.01 * x; });
  const auto deg = write_float_tiff(tmp, "deg.tif", [](int x, int) { return 1.5 * x; });
  const auto small = write_float_tiff(
      tmp, "small.tif", [](int, int) { return 1.0; }, 20, 20);
  const auto neg = write_float_tiff(tmp, "neg.tif", [](int x, int) { return x == 3 ? -2.0 : 1.0; });
  const auto nan_img =
      write_float_tiff(tmp, "nan.tif", [](int x, int y) { return x == 5 && y == 2 ? std::nan("") : 1.0 * x; });
  const auto flat = write_float_tiff(tmp, "flat.tif", [](int, int) { return 7.0; });
  const std::string st = " --orientation structure-tensor";
  const std::string am = " --orientation angle-map";
  expect_failure("analyze defects " + rad + am + " --angle-direction ccw" + out, 2,
                 {"--orientation angle-map needs --angle-unit rad or deg"});
  expect_failure("analyze defects " + rad + am + " --angle-unit rad" + out, 2,
                 {"--orientation angle-map needs --angle-direction ccw or cw", "flips every defect's charge"});
  expect_failure(
      "analyze defects " + deg + am + " --angle-unit rad --angle-direction cw" + out, 3,
      {"'" + deg +
       "': angle 7.5 at row 0, column 5 is outside [-2 pi, 2 pi] radians; is the map in degrees? (--angle-unit deg)"});
  expect_failure("analyze defects " + rad + am + " --angle-unit rad --angle-direction cw --weight " + small + out, 3,
                 {"'" + small + "' is 20x20 pixels but the angle map '" + rad + "' is 64x48"});
  expect_failure("analyze defects " + rad + am + " --angle-unit rad --angle-direction cw --weight " + neg + out, 3,
                 {"'" + neg + "': weight -2 at row 0, column 3 is not a finite non-negative number"});
  expect_failure("analyze defects " + nan_img + st + out, 3,
                 {"'" + nan_img + "': pixel value nan at row 2, column 5 is not a finite number"});
  expect_failure("analyze defects " + grey + st + " --sigma 0" + out, 2,
                 {"--sigma must be positive for the structure tensor"});
  expect_failure("analyze defects " + grey + st + " --sigma 100" + out, 2,
                 {"--sigma 100 is larger than the 64 x 48 image"});
  expect_failure("analyze defects " + grey + st + " --tensor moment" + out, 2,
                 {"--tensor applies to --orientation cell-shape only"});
  expect_failure("analyze defects " + grey + st + " --weight " + rad + out, 2,
                 {"--weight applies to --orientation angle-map only"});
  expect_failure("analyze defects " + grey + " --sigma 3" + out, 2,
                 {"--sigma applies to --orientation structure-tensor or angle-map"});
  expect_failure("analyze defects " + write_trajectory(tmp, "t.h5", 1, false) + st + out, 3,
                 {"is a cellfield trajectory, not an image"});
  // A uniform image has no orientation anywhere: reported, not an error.
  const Result r = run("analyze defects " + flat + st + out);
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("warning: frames 0 (1 of 1): no point of the image has an energy tr J (structure "
                          "tensor) of at least 0.1 times its mean (a uniform image?)"),
            std::string::npos)
      << r.output;
}

TEST(Errors, ResumeWithASmallerPatchRefusedUnlessTheCellsFit) {
  TempDir tmp;
  const auto cfg = write_text(tmp, "small.toml", kSmall);
  const std::string out = tmp.file("o");
  ASSERT_EQ(run("run " + cfg + " -q --threads 1 --out " + out).code, 0);
  // Too small for the discs the parameters describe: refused by the
  // configuration check before the checkpoint is read (patches shrink on
  // resume only with numerics.grow_patch = false).
  expect_failure("run " + cfg +
                     " -q --threads 1 --resume --set run.t_end=0.02 --set numerics.patch_size=40 "
                     "--set numerics.grow_patch=false --out " + out,
                 2, {"'numerics.patch_size'", "a patch of 40 points", "too small for cells of radius"});
  // Another changed parameter is still refused, naming it.
  expect_failure("run " + cfg + " -q --threads 1 --resume --set physics.v0=2 --out " + out, 2,
                 {"--resume: parameter 'physics.v0' = 2", "differs from the checkpoint's 1"});
  // (A patch that holds the discs but not the cells as they are now is refused
  // by Simulation::restore naming numerics.patch_size and the smallest size
  // that fits: ResumePatch.SmallerPatchRefusedUnlessEveryCellFits.)
  // Larger: the run continues on the re-embedded patches.
  const Result r =
      run("run " + cfg + " -q --threads 1 --resume --set run.t_end=0.02 --set numerics.patch_size=72 --out " + out);
  EXPECT_EQ(r.code, 0) << r.output;
  io::TrajectoryReader t(out + "/trajectory.h5");
  EXPECT_EQ(t.layout().patch_size, 72);
  EXPECT_EQ(t.n_frames(), 3);
}
