// NumPy .npy label arrays read directly: 2-D = one image, 3-D = frames, C and
// Fortran order, little and big endian, integer, bool and float types; pickled
// object arrays (Cellpose _seg.npy) refused with how to export the masks.
// Files are written byte by byte here from the format's specification, and,
// where the system python has NumPy, by numpy.save itself.
#include <gtest/gtest.h>

#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

#include "cellfield/io/error.hpp"
#include "cellfield/io/frame_source.hpp"
#include "cellfield/io/label_image.hpp"
#include "temp_dir.hpp"

using namespace cellfield;

namespace {

// A version-1 .npy file: magic, header dict padded to a multiple of 64 bytes,
// data.
void write_npy(const std::string& path, const std::string& descr, bool fortran, const std::string& shape,
               const std::string& data) {
  std::string dict =
      "{'descr': '" + descr + "', 'fortran_order': " + (fortran ? "True" : "False") + ", 'shape': " + shape + ", }";
  const std::size_t total = 10 + dict.size() + 1;
  dict += std::string((64 - total % 64) % 64, ' ') + "\n";
  std::ofstream f(path, std::ios::binary);
  f.write("\x93NUMPY\x01\x00", 8);
  const std::uint16_t n = std::uint16_t(dict.size());
  const char len[2] = {char(n & 0xff), char(n >> 8)};
  f.write(len, 2);
  f << dict << data;
}

template <class T>
std::string bytes(const std::vector<T>& v, bool big_endian = false) {
  std::string s;
  for (T x : v) {
    char b[sizeof(T)];
    std::memcpy(b, &x, sizeof(T));
    if (big_endian) std::reverse(b, b + sizeof(T));
    s.append(b, sizeof(T));
  }
  return s;
}

// A 5 x 4 image (row-major) with labels 0..3.
const std::vector<std::uint16_t> kImg{0, 1, 1, 0, 2, 0, 1, 1, 2, 2, 0, 3, 3, 3, 0, 0, 7, 7, 0, 1};
constexpr int kNx = 5, kNy = 4;

std::string error_of(const std::string& path) {
  try {
    io::LabelStack s(path);
    for (int k = 0; k < s.info().n_frames; ++k) s.read(k);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(NpyLabels, TwoDimensionalUint16IsOneImage) {
  synth::TempDir tmp;
  const std::string p = tmp.file("masks.npy");
  write_npy(p, "<u2", false, "(4, 5)", bytes(kImg));
  const auto img = io::read_label_image(p);
  ASSERT_EQ(img.nx, kNx);
  ASSERT_EQ(img.ny, kNy);
  for (std::size_t i = 0; i < kImg.size(); ++i) EXPECT_EQ(img.labels[i], kImg[i]) << i;
  const auto src = io::open_frame_source(p);
  EXPECT_EQ(src->n_frames(), 1);
  EXPECT_EQ(src->read(0).cells.size(), 4u);  // labels 1, 2, 3 and 7
}

TEST(NpyLabels, ThreeDimensionalArrayIsFrames) {
  synth::TempDir tmp;
  const std::string p = tmp.file("movie.npy");
  std::vector<std::int32_t> v;
  for (int t = 0; t < 3; ++t)
    for (auto l : kImg) v.push_back(l ? std::int32_t(l + 10 * t) : 0);
  write_npy(p, "<i4", false, "(3, 4, 5)", bytes(v));
  io::LabelStack s(p);
  ASSERT_EQ(s.info().n_frames, 3);
  EXPECT_EQ(s.info().kind, "NumPy");
  for (int t = 0; t < 3; ++t) {
    const auto img = s.read(t);
    for (std::size_t i = 0; i < kImg.size(); ++i)
      EXPECT_EQ(img.labels[i], kImg[i] ? kImg[i] + 10u * t : 0u) << t << " " << i;
  }
}

TEST(NpyLabels, BigEndianFloatAndFortranOrder) {
  synth::TempDir tmp;
  // float64, big endian, C order.
  std::vector<double> d(kImg.begin(), kImg.end());
  write_npy(tmp.file("be.npy"), ">f8", false, "(4, 5)", bytes(d, true));
  // uint8, Fortran order: column-major, the row index fastest.
  std::vector<std::uint8_t> fo;
  for (int x = 0; x < kNx; ++x)
    for (int y = 0; y < kNy; ++y) fo.push_back(std::uint8_t(kImg[std::size_t(y * kNx + x)]));
  write_npy(tmp.file("fortran.npy"), "|u1", true, "(4, 5)", bytes(fo));
  // A 3-D Fortran-order array: element (t, y, x) at t + nt (y + ny x).
  std::vector<std::uint16_t> f3(2 * kImg.size());
  for (int t = 0; t < 2; ++t)
    for (int y = 0; y < kNy; ++y)
      for (int x = 0; x < kNx; ++x)
        f3[std::size_t(t + 2 * (y + kNy * x))] = std::uint16_t(kImg[std::size_t(y * kNx + x)] * (t + 1));
  write_npy(tmp.file("fortran3.npy"), "<u2", true, "(2, 4, 5)", bytes(f3));
  for (const char* name : {"be.npy", "fortran.npy"}) {
    const auto img = io::read_label_image(tmp.file(name));
    for (std::size_t i = 0; i < kImg.size(); ++i) EXPECT_EQ(img.labels[i], kImg[i]) << name << " " << i;
  }
  io::LabelStack s(tmp.file("fortran3.npy"));
  ASSERT_EQ(s.info().n_frames, 2);
  for (int t = 0; t < 2; ++t) {
    const auto img = s.read(t);
    for (std::size_t i = 0; i < kImg.size(); ++i) EXPECT_EQ(img.labels[i], kImg[i] * (t + 1u)) << t << " " << i;
  }
}

TEST(NpyLabels, RefusedArrays) {
  synth::TempDir tmp;
  // A pickled object array (what np.save writes for a dict, as Cellpose's
  // _seg.npy).
  write_npy(tmp.file("img_seg.npy"), "|O", false, "()", "\x80\x04\x95.");
  const std::string e = error_of(tmp.file("img_seg.npy"));
  EXPECT_NE(e.find("pickled"), std::string::npos) << e;
  EXPECT_NE(e.find("Cellpose"), std::string::npos) << e;
  EXPECT_NE(e.find("['masks']"), std::string::npos) << e;
  write_npy(tmp.file("4d.npy"), "<u1", false, "(1, 1, 4, 5)", std::string(20, '\0'));
  EXPECT_NE(error_of(tmp.file("4d.npy")).find("4 dimensions"), std::string::npos);
  write_npy(tmp.file("short.npy"), "<u2", false, "(4, 5)", std::string(10, '\0'));
  EXPECT_NE(error_of(tmp.file("short.npy")).find("fewer bytes"), std::string::npos);
  std::vector<double> frac(kImg.begin(), kImg.end());
  frac[3] = 0.5;
  write_npy(tmp.file("intensity.npy"), "<f8", false, "(4, 5)", bytes(frac));
  EXPECT_NE(error_of(tmp.file("intensity.npy")).find("is not a label"), std::string::npos);
  write_npy(tmp.file("complex.npy"), "<c16", false, "(4, 5)", std::string(320, '\0'));
  EXPECT_NE(error_of(tmp.file("complex.npy")).find("not a label type"), std::string::npos);
  std::ofstream(tmp.file("text.npy")) << "not numpy";
  EXPECT_NE(error_of(tmp.file("text.npy")).find("not a NumPy .npy file"), std::string::npos);
}

TEST(NpyLabels, AgreesWithNumpySave) {
  if (std::system("/usr/bin/python3 -c 'import numpy' > /dev/null 2>&1") != 0)
    GTEST_SKIP() << "no NumPy in /usr/bin/python3";
  synth::TempDir tmp;
  const std::string dir = tmp.path().string();
  const std::string script =
      "import numpy as np\n"
      "m = (np.arange(3 * 40 * 50).reshape(3, 40, 50) * 7919 % "
      "65521).astype(np.uint32)\n"
      "np.save('" +
      dir +
      "/stack.npy', m)\n"
      "np.save('" +
      dir +
      "/frame_be.npy', m[1].astype('>i8'))\n"
      "np.save('" +
      dir +
      "/frame_f.npy', np.asfortranarray(m[2].astype(np.uint16)))\n"
      "m.tofile('" +
      dir +
      "/raw.u32')\n"
      "np.save('" +
      dir +
      "/cells_seg.npy', {'masks': m[0], 'outlines': m[0] * 0}, "
      "allow_pickle=True)\n";
  std::ofstream(tmp.file("make.py")) << script;
  ASSERT_EQ(std::system(("/usr/bin/python3 " + tmp.file("make.py")).c_str()), 0);
  std::vector<std::uint32_t> raw(3 * 40 * 50);
  std::ifstream(tmp.file("raw.u32"), std::ios::binary)
      .read(reinterpret_cast<char*>(raw.data()), std::streamsize(raw.size() * 4));
  io::LabelStack s(tmp.file("stack.npy"));
  ASSERT_EQ(s.info().n_frames, 3);
  for (int t = 0; t < 3; ++t) {
    const auto img = s.read(t);
    ASSERT_EQ(img.nx, 50);
    ASSERT_EQ(img.ny, 40);
    EXPECT_TRUE(std::equal(img.labels.begin(), img.labels.end(), raw.begin() + t * 2000)) << t;
  }
  const auto be = io::read_label_image(tmp.file("frame_be.npy"));
  EXPECT_TRUE(std::equal(be.labels.begin(), be.labels.end(), raw.begin() + 2000));
  const auto fo = io::read_label_image(tmp.file("frame_f.npy"));
  EXPECT_TRUE(std::equal(fo.labels.begin(), fo.labels.end(), raw.begin() + 4000));
  EXPECT_NE(error_of(tmp.file("cells_seg.npy")).find("Cellpose"), std::string::npos);
}
