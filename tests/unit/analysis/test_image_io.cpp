// Label image readers: every container round-trips, and bad input gets an
// error that names the problem.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <hdf5.h>

#include <cstdint>
#include <fstream>
#include <limits>
#include <vector>

#include "cellfield/io/error.hpp"
#include "cellfield/io/frame_source.hpp"
#include "cellfield/io/label_image.hpp"
#include "synthetic.hpp"
#include "temp_dir.hpp"

using namespace cellfield;
using synth::TempDir;
using ::testing::HasSubstr;

namespace {

io::LabelImage small_labels(std::uint32_t base = 0) {
  // Three cells of different shapes with a background gap; rows differ from
  // columns so that a transposed read would fail.
  io::LabelImage img;
  img.nx = 7;
  img.ny = 5;
  img.labels = {0, 1, 1, 0, 2, 2, 2,  //
                0, 1, 1, 0, 2, 2, 2,  //
                0, 0, 0, 0, 0, 0, 0,  //
                3, 3, 3, 3, 0, 2, 2,  //
                3, 3, 3, 3, 0, 0, 0};
  for (auto& v : img.labels)
    if (v) v += base;
  return img;
}

std::vector<double> as_double(const io::LabelImage& img) { return {img.labels.begin(), img.labels.end()}; }

void write_h5(const std::string& path, const std::string& name, const std::vector<hsize_t>& dims,
              const std::vector<double>& data, hid_t file_type) {
  const hid_t f = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  const hid_t s = H5Screate_simple(int(dims.size()), dims.data(), nullptr);
  const hid_t d = H5Dcreate2(f, name.c_str(), file_type, s, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  H5Dwrite(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, data.data());
  H5Dclose(d);
  H5Sclose(s);
  H5Fclose(f);
}

// Expects `fn` to throw InputError whose message contains every fragment.
template <class F>
void expect_input_error(F fn, std::initializer_list<const char*> fragments) {
  try {
    fn();
    FAIL() << "no InputError thrown";
  } catch (const InputError& e) {
    for (const char* frag : fragments) EXPECT_THAT(e.what(), HasSubstr(frag));
  }
}

}  // namespace

TEST(ImageIo, TiffRoundTripAllIntegerDepths) {
  TempDir tmp;
  const io::LabelImage img = small_labels(200);  // labels up to 203 fit 8 bits
  for (auto [sample, name] : {std::pair{io::TiffSample::u8, "u8.tif"}, std::pair{io::TiffSample::u16, "u16.tif"},
                              std::pair{io::TiffSample::u32, "u32.tif"}, std::pair{io::TiffSample::f32, "f32.tif"},
                              std::pair{io::TiffSample::f64, "f64.tif"}}) {
    io::write_tiff_stack(tmp.file(name), img.nx, img.ny, {as_double(img)}, sample);
    const io::LabelImage back = io::read_label_image(tmp.file(name));
    EXPECT_EQ(back.nx, img.nx) << name;
    EXPECT_EQ(back.ny, img.ny) << name;
    EXPECT_EQ(back.labels, img.labels) << name;
  }
}

TEST(ImageIo, LargeLabelsSurvive32Bit) {
  TempDir tmp;
  const io::LabelImage img = small_labels(70000);  // beyond 16 bits
  io::write_label_tiff(tmp.file("big.tif"), {img});
  EXPECT_EQ(io::read_label_image(tmp.file("big.tif")).labels, img.labels);
}

TEST(ImageIo, MultiPageTiffIsATimeSeries) {
  TempDir tmp;
  const std::vector<io::LabelImage> frames = {small_labels(0), small_labels(10), small_labels(20)};
  io::write_label_tiff(tmp.file("stack.tif"), frames);
  io::ImageOptions opts;
  opts.pixel_size = 0.5;
  opts.frame_interval = 3.0;
  const auto src = io::open_frame_source(tmp.file("stack.tif"), opts);
  ASSERT_EQ(src->n_frames(), 3);
  EXPECT_FALSE(src->is_simulation());
  for (int k = 0; k < 3; ++k) {
    const io::Frame f = src->read(k);
    EXPECT_DOUBLE_EQ(f.time, 3.0 * k);
    EXPECT_DOUBLE_EQ(f.grid.h, 0.5);
    EXPECT_FALSE(f.grid.periodic);
    ASSERT_EQ(f.cells.size(), 3u);
    EXPECT_EQ(f.cells[0].label, 1 + 10 * k);
  }
  expect_input_error([&] { io::read_label_image(tmp.file("stack.tif")); }, {"3 frames", "2-D image is expected"});
}

TEST(ImageIo, PngGrey8And16Bit) {
  TempDir tmp;
  io::write_label_png(tmp.file("a8.png"), small_labels(100), 8);
  io::write_label_png(tmp.file("a16.png"), small_labels(60000), 16);
  EXPECT_EQ(io::read_label_image(tmp.file("a8.png")).labels, small_labels(100).labels);
  EXPECT_EQ(io::read_label_image(tmp.file("a16.png")).labels, small_labels(60000).labels);
}

TEST(ImageIo, Hdf5Datasets2DAnd3D) {
  TempDir tmp;
  const io::LabelImage a = small_labels(0), b = small_labels(5);
  write_h5(tmp.file("one.h5"), "/seg", {hsize_t(a.ny), hsize_t(a.nx)}, as_double(a), H5T_STD_U16LE);
  EXPECT_EQ(io::read_label_image(tmp.file("one.h5") + ":/seg").labels, a.labels);
  std::vector<double> both = as_double(a);
  const auto bd = as_double(b);
  both.insert(both.end(), bd.begin(), bd.end());
  write_h5(tmp.file("movie.h5"), "/labels", {2, hsize_t(a.ny), hsize_t(a.nx)}, both, H5T_STD_U32LE);
  const auto frames = io::read_label_stack(tmp.file("movie.h5") + ":/labels");
  ASSERT_EQ(frames.size(), 2u);
  EXPECT_EQ(frames[1].labels, b.labels);
  // Float datasets are accepted when integral and refused otherwise.
  std::vector<double> frac = as_double(a);
  frac[1] = 1.25;
  write_h5(tmp.file("frac.h5"), "/seg", {hsize_t(a.ny), hsize_t(a.nx)}, frac, H5T_IEEE_F32LE);
  expect_input_error([&] { io::read_label_image(tmp.file("frac.h5") + ":/seg"); }, {"frac.h5", "1.25", "not a label"});
  write_h5(tmp.file("four.h5"), "/x", {1, 1, hsize_t(a.ny), hsize_t(a.nx)}, as_double(a), H5T_STD_U8LE);
  expect_input_error([&] { io::read_label_stack(tmp.file("four.h5") + ":/x"); }, {"4 dimensions"});
  expect_input_error([&] { io::read_label_stack(tmp.file("one.h5") + ":/nope"); }, {"no dataset", "/nope"});
}

// A chunked 3-D dataset may claim 2^31 - 1 frames in a file of a few kB
// (unwritten chunks read as the fill value). Opening it must not cost memory
// per claimed frame (it did: one entry per frame, about 150 GB); frames are
// read on demand, each from its own slice.
TEST(ImageIo, Hdf5StackClaimingBillionsOfFramesOpensAtOnce) {
  TempDir tmp;
  const io::LabelImage a = small_labels(0);
  const hsize_t n = hsize_t(std::numeric_limits<int>::max());
  const hsize_t dims[3] = {n, hsize_t(a.ny), hsize_t(a.nx)}, chunk[3] = {1, dims[1], dims[2]};
  const std::string path = tmp.file("sparse.h5");
  const hid_t f = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  const hid_t s = H5Screate_simple(3, dims, nullptr);
  const hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
  H5Pset_chunk(dcpl, 3, chunk);
  const hid_t d = H5Dcreate2(f, "/labels", H5T_STD_U32LE, s, H5P_DEFAULT, dcpl, H5P_DEFAULT);
  // Only frame 1000 is written.
  const hsize_t start[3] = {1000, 0, 0}, count[3] = {1, dims[1], dims[2]};
  H5Sselect_hyperslab(s, H5S_SELECT_SET, start, nullptr, count, nullptr);
  const hid_t mem = H5Screate_simple(3, count, nullptr);
  H5Dwrite(d, H5T_NATIVE_UINT32, mem, s, H5P_DEFAULT, a.labels.data());
  H5Sclose(mem);
  H5Dclose(d);
  H5Pclose(dcpl);
  H5Sclose(s);
  H5Fclose(f);
  io::LabelStack stack(path + ":/labels");
  EXPECT_EQ(stack.info().n_frames, std::numeric_limits<int>::max());
  EXPECT_EQ(stack.read(1000).labels, a.labels);
  const io::LabelImage last = stack.read(std::numeric_limits<int>::max() - 1);
  EXPECT_EQ(last.nx, a.nx);
  EXPECT_EQ(last.ny, a.ny);
  EXPECT_EQ(last.labels, std::vector<std::uint32_t>(a.labels.size(), 0u));
}

TEST(ImageIo, FolderOfNumberedImagesInNaturalOrder) {
  TempDir tmp;
  // Written out of order and with a two-digit number: 2 < 10 numerically.
  io::write_label_png(tmp.file("t10.png"), small_labels(30), 8);
  io::write_label_png(tmp.file("t2.png"), small_labels(20), 8);
  io::write_label_tiff(tmp.file("t1.tif"), {small_labels(10)});
  { std::ofstream(tmp.file("notes.txt")) << "ignored"; }
  const auto frames = io::read_label_stack(tmp.path().string());
  ASSERT_EQ(frames.size(), 3u);
  EXPECT_EQ(frames[0].labels, small_labels(10).labels);
  EXPECT_EQ(frames[1].labels, small_labels(20).labels);
  EXPECT_EQ(frames[2].labels, small_labels(30).labels);
}

TEST(ImageIo, LabelImageBecomesIndicatorPatches) {
  const io::LabelImage img = small_labels();
  const io::Frame f = io::frame_from_labels(img, {}, 0, "mem");
  ASSERT_EQ(f.cells.size(), 3u);
  for (const auto& c : f.cells) {
    long inside = 0;
    for (int b = 0; b < c.patch.h; ++b)
      for (int a = 0; a < c.patch.w; ++a) {
        const float v = c.at(a, b);
        ASSERT_TRUE(v == 1.0f || v == -1.0f);
        const int x = c.patch.ox + a, y = c.patch.oy + b;
        const bool in_img = x >= 0 && y >= 0 && x < img.nx && y < img.ny;
        EXPECT_EQ(v > 0, in_img && img.at(x, y) == std::uint32_t(c.label));
        inside += v > 0;
        // The margin ring is outside.
        if (a < io::kLabelPatchMargin || b < io::kLabelPatchMargin || a >= c.patch.w - io::kLabelPatchMargin ||
            b >= c.patch.h - io::kLabelPatchMargin) {
          EXPECT_LT(v, 0);
        }
      }
    EXPECT_EQ(inside, std::count(img.labels.begin(), img.labels.end(), std::uint32_t(c.label)));
  }
}

TEST(ImageIo, SkeletonBecomesLabels) {
  // 1-pixel membranes (255) on zero cells: a 3 x 2 grid of cells.
  io::LabelImage sk;
  sk.nx = 31;
  sk.ny = 21;
  sk.labels.assign(std::size_t(sk.nx) * sk.ny, 0);
  for (int y = 0; y < sk.ny; ++y)
    for (int x = 0; x < sk.nx; ++x)
      if (x % 10 == 0 || y % 10 == 0) sk.labels[std::size_t(y) * sk.nx + x] = 255;
  EXPECT_TRUE(io::looks_like_skeleton(sk));
  const io::LabelImage lab = io::skeleton_to_labels(sk);
  EXPECT_EQ(*std::max_element(lab.labels.begin(), lab.labels.end()), 6u);
  EXPECT_EQ(lab.at(0, 0), 0u);
  EXPECT_EQ(lab.at(5, 5), 1u);
  EXPECT_EQ(lab.at(25, 15), 6u);
  // Through a source: auto-detected.
  TempDir tmp;
  io::write_label_png(tmp.file("skel.png"), sk, 8);
  const io::Frame f = io::open_frame_source(tmp.file("skel.png"))->read(0);
  EXPECT_EQ(f.cells.size(), 6u);
  // A filled single-cell mask is not a skeleton.
  io::LabelImage blob;
  blob.nx = blob.ny = 20;
  blob.labels.assign(400, 0);
  for (int y = 5; y < 15; ++y)
    for (int x = 4; x < 16; ++x) blob.labels[std::size_t(y) * 20 + x] = 1;
  EXPECT_FALSE(io::looks_like_skeleton(blob));
}

// ---- bad input -------------------------------------------------------------

TEST(ImageIoErrors, NoCells) {
  io::LabelImage empty;
  empty.nx = 8;
  empty.ny = 6;
  empty.labels.assign(48, 0);
  expect_input_error([&] { io::frame_from_labels(empty, {}, 4, "empty.tif"); }, {"empty.tif", "frame 4", "no cells"});
}

TEST(ImageIoErrors, SingleLabel) {
  TempDir tmp;
  io::LabelImage one;
  one.nx = one.ny = 20;
  one.labels.assign(400, 0);
  for (int y = 5; y < 15; ++y)
    for (int x = 4; x < 16; ++x) one.labels[std::size_t(y) * 20 + x] = 7;
  io::write_label_tiff(tmp.file("one.tif"), {one});
  const auto src = io::open_frame_source(tmp.file("one.tif"));
  expect_input_error([&] { src->read(0); }, {"one.tif", "single label", "7"});
}

TEST(ImageIoErrors, MismatchedFrameSizes) {
  TempDir tmp;
  io::write_label_png(tmp.file("f1.png"), small_labels(), 8);
  io::write_label_png(tmp.file("f2.png"), synth::square_grid(2, 2, 4, 1), 8);
  expect_input_error([&] { io::LabelStack s(tmp.path().string()); }, {"different sizes", "f2.png", "7x5"});
}

TEST(ImageIoErrors, MismatchedPagesOfATiffStack) {
  TempDir tmp;
  io::write_label_tiff(tmp.file("stack.tif"), {small_labels(), small_labels(), synth::square_grid(3, 2, 5, 1)});
  expect_input_error([&] { io::open_frame_source(tmp.file("stack.tif")); },
                     {"stack.tif", "different sizes", "page 2", "17x11", "7x5"});
}

TEST(ImageIoErrors, FloatImageWithNonIntegralValues) {
  TempDir tmp;
  std::vector<double> px = as_double(small_labels());
  px[10] = 2.5;  // an intensity, not a label
  io::write_tiff_stack(tmp.file("intensity.tif"), 7, 5, {px}, io::TiffSample::f32);
  expect_input_error([&] { io::read_label_image(tmp.file("intensity.tif")); }, {"intensity.tif", "2.5", "not a label"});
  px[10] = -3;
  io::write_tiff_stack(tmp.file("negative.tif"), 7, 5, {px}, io::TiffSample::f64);
  expect_input_error([&] { io::read_label_image(tmp.file("negative.tif")); }, {"-3", "not a label"});
}

TEST(ImageIoErrors, UnreadableAndUnknownFiles) {
  TempDir tmp;
  { std::ofstream(tmp.file("broken.tif")) << "this is not a TIFF"; }
  { std::ofstream(tmp.file("broken.png")) << "nor a PNG"; }
  { std::ofstream(tmp.file("table.csv")) << "a,b\n"; }
  expect_input_error([&] { io::read_label_image(tmp.file("broken.tif")); }, {"broken.tif"});
  expect_input_error([&] { io::read_label_image(tmp.file("broken.png")); }, {"broken.png", "not a PNG"});
  expect_input_error([&] { io::read_label_image(tmp.file("table.csv")); }, {"table.csv", "unknown image type"});
  expect_input_error([&] { io::read_label_image(tmp.file("missing.tif")); }, {"missing.tif", "does not exist"});
}

TEST(ImageIoErrors, ThreeDWhereTwoDExpected) {
  TempDir tmp;
  io::write_label_tiff(tmp.path().string() + "/stack_1.tif", {small_labels(), small_labels()});
  expect_input_error([&] { io::LabelStack s(tmp.path().string()); },
                     {"stack_1.tif", "multi-page", "2-D image is expected"});
}
