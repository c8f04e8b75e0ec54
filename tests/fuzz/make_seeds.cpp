// Writes the binary seed corpus of the fuzz targets (tests/fuzz/corpus/): tiny
// valid label images (single files, HDF5 datasets, folder inputs) and
// trajectories. Run by scripts/fuzz.sh --seeds; the
// output is committed, so this only matters when the formats change.
#include <hdf5.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "cellfield/io/label_image.hpp"
#include "cellfield/io/trajectory.hpp"

using namespace cellfield;

namespace {

// One dataset /labels (dims, file type, optionally chunked + deflate) holding
// `data` converted by HDF5 from doubles.
void write_h5_labels(const std::string& path, const std::vector<hsize_t>& dims, hid_t file_type,
                     const std::vector<double>& data, bool deflate) {
  const hid_t f = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  const hid_t s = H5Screate_simple(int(dims.size()), dims.data(), nullptr);
  const hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
  if (deflate) {
    H5Pset_chunk(dcpl, int(dims.size()), dims.data());
    H5Pset_deflate(dcpl, 6);
  }
  const hid_t d = H5Dcreate2(f, "/labels", file_type, s, H5P_DEFAULT, dcpl, H5P_DEFAULT);
  H5Dwrite(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, data.data());
  H5Dclose(d);
  H5Pclose(dcpl);
  H5Sclose(s);
  H5Fclose(f);
}

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// A fuzz_label_folder input: the images joined by its separator.
void write_folder_seed(const std::string& path, const std::vector<std::string>& images) {
  static const std::string sep = "\n--next image--\n";  // kSeparator of fuzz_label_folder.cpp
  std::ofstream out(path, std::ios::binary);
  for (std::size_t k = 0; k < images.size(); ++k) out << (k ? sep : "") << slurp(images[k]);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s CORPUS_DIR\n", argv[0]);
    return 2;
  }
  const std::string dir = argv[1];
  for (const char* sub : {"label_image", "label_hdf5", "label_folder", "trajectory"})
    std::filesystem::create_directories(dir + "/" + sub);
  io::LabelImage img;
  img.nx = 9;
  img.ny = 7;
  img.labels = {0, 1, 1, 0, 2, 2, 2, 2, 0,  //
                0, 1, 1, 0, 2, 2, 2, 2, 0,  //
                0, 0, 0, 0, 0, 0, 0, 0, 0,  //
                3, 3, 3, 3, 0, 5, 5, 5, 5,  //
                3, 3, 3, 3, 0, 5, 5, 5, 5,  //
                3, 3, 3, 3, 0, 0, 0, 0, 0,  //
                0, 0, 0, 0, 0, 9, 9, 9, 9};
  std::vector<double> px(img.labels.begin(), img.labels.end());
  io::write_tiff_stack(dir + "/label_image/u8.tif", 9, 7, {px}, io::TiffSample::u8);
  io::write_tiff_stack(dir + "/label_image/f32_stack.tif", 9, 7, {px, px}, io::TiffSample::f32);
  io::write_label_tiff(dir + "/label_image/u32.tif", {img});
  io::write_label_png(dir + "/label_image/g8.png", img, 8);
  io::write_label_png(dir + "/label_image/g16.png", img, 16);

  // HDF5 label datasets (fuzz_label_hdf5 reads FILE:/labels).
  std::vector<double> stack2(px);
  stack2.insert(stack2.end(), px.begin(), px.end());
  write_h5_labels(dir + "/label_hdf5/u8.h5", {7, 9}, H5T_STD_U8LE, px, false);
  write_h5_labels(dir + "/label_hdf5/i64_deflate.h5", {7, 9}, H5T_STD_I64LE, px, true);
  write_h5_labels(dir + "/label_hdf5/f32_stack.h5", {2, 7, 9}, H5T_IEEE_F32LE, stack2, false);
  write_h5_labels(dir + "/label_hdf5/u16be_stack_deflate.h5", {2, 7, 9}, H5T_STD_U16BE, stack2, true);

  // Folders (fuzz_label_folder): two or three images of the same size, and a
  // pair of different sizes.
  io::LabelImage narrow = img;
  narrow.nx = 7;
  narrow.labels.clear();
  for (int y = 0; y < img.ny; ++y)
    for (int x = 0; x < 7; ++x) narrow.labels.push_back(img.at(x, y));
  io::write_label_png(dir + "/label_folder/narrow.png.tmp", narrow, 8);
  const std::string li = dir + "/label_image/";
  write_folder_seed(dir + "/label_folder/tif_tif", {li + "u8.tif", li + "u32.tif"});
  write_folder_seed(dir + "/label_folder/png_tif_png", {li + "g8.png", li + "u8.tif", li + "g16.png"});
  write_folder_seed(dir + "/label_folder/sizes_differ", {li + "g8.png", dir + "/label_folder/narrow.png.tmp"});
  std::remove((dir + "/label_folder/narrow.png.tmp").c_str());

  io::ParamRegistry reg;
  reg.real("physics.eps", 1.0, 0, 10, "length", "interface width");
  const io::Params params = io::parse_params(reg, "", "seed");
  // traj0: full, uncompressed, no fields; traj1: full, deflate, one field;
  // traj2: compact level sets (version 2), deflate, one field.
  for (int z : {0, 1, 2}) {
    io::TrajectoryLayout lay;
    lay.grid = {16, 16, 1.0, true};
    lay.n_cells = 2;
    lay.patch_size = 4;
    lay.model = "polar";
    lay.energy_terms = {"cahn_hilliard"};
    lay.cell_fields = z ? std::vector<std::string>{"Px"} : std::vector<std::string>{};
    lay.cell_scalars = {"S11"};
    lay.compression = z ? 1 : 0;
    lay.level_sets = z == 2 ? io::LevelSetStorage::compact : io::LevelSetStorage::full;
    io::TrajectoryWriter w(dir + "/trajectory/traj" + std::to_string(z) + ".h5", lay, params);
    for (int k = 0; k < 2; ++k) {
      io::Frame f;
      f.time = k;
      f.step = k;
      f.energy = {{"cahn_hilliard", 1.0}};
      for (int i = 0; i < 2; ++i) {
        io::CellRecord c;
        c.label = i;
        c.patch = {4 * i, 2, 4, 4};
        for (int j = 0; j < 16; ++j) c.phi.push_back(float(std::sin(j + i + k)));
        if (z) c.fields["Px"] = c.phi;
        c.scalars["S11"] = 0.5;
        c.com = {1, 2};
        c.velocity = {0, 0};
        c.polarity = {1, 0};
        c.orientation = 0;
        f.cells.push_back(c);
      }
      w.append(f);
    }
  }
  io::Checkpoint cp;
  cp.step = 3;
  cp.time = 0.5;
  cp.n_frames = 1;
  cp.params_toml = params.to_toml();
  cp.reals["phi"] = {0.5, -0.5, 1.0};
  cp.ints["offset"] = {1, 2};
  io::write_checkpoint(dir + "/trajectory/checkpoint.h5", cp);
  return 0;
}
