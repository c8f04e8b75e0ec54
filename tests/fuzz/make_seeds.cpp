// Writes the binary seed corpus of the fuzz targets (tests/fuzz/corpus/): tiny
// valid label images and trajectories. Run by scripts/fuzz.sh --seeds; the
// output is committed, so this only matters when the formats change.
#include <cmath>
#include <cstdio>
#include <string>

#include "cellfield/io/label_image.hpp"
#include "cellfield/io/trajectory.hpp"

using namespace cellfield;

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s CORPUS_DIR\n", argv[0]);
    return 2;
  }
  const std::string dir = argv[1];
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

  io::ParamRegistry reg;
  reg.real("physics.eps", 1.0, 0, 10, "length", "interface width");
  const io::Params params = io::parse_params(reg, "", "seed");
  for (int z : {0, 1}) {
    io::TrajectoryLayout lay;
    lay.grid = {16, 16, 1.0, true};
    lay.n_cells = 2;
    lay.patch_size = 4;
    lay.model = "polar";
    lay.energy_terms = {"cahn_hilliard"};
    lay.cell_fields = z ? std::vector<std::string>{"Px"} : std::vector<std::string>{};
    lay.cell_scalars = {"S11"};
    lay.compression = z;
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
