#pragma once
// Constructed images for the image-orientation tests: textures that follow a
// known director field, outlines rendered from label images, sparse tissue
// with known defects, and an in-memory GreySource. Built from geometry only.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include "cellfield/io/grey_source.hpp"
#include "cellfield/io/label_image.hpp"
#include "nematic_synth.hpp"
#include "synthetic.hpp"

namespace cellfield::synth {

// Frames held in memory.
class VectorGreySource final : public io::GreySource {
 public:
  VectorGreySource(std::vector<io::GreyImage> frames, double h = 1, double dt = 1, std::string name = "image")
      : frames_(std::move(frames)), h_(h), dt_(dt), name_(std::move(name)) {}
  int n_frames() const override { return int(frames_.size()); }
  io::GreyImage read(int k) const override { return frames_.at(std::size_t(k)); }
  double time(int k) const override { return k * dt_; }
  double pixel_size() const override { return h_; }
  std::string name() const override { return name_; }
  std::string description() const override { return name_ + " in memory"; }

 private:
  std::vector<io::GreyImage> frames_;
  double h_, dt_;
  std::string name_;
};

inline io::GreyImage grey_image(int nx, int ny, const std::function<double(double, double)>& f) {
  io::GreyImage g;
  g.nx = nx;
  g.ny = ny;
  g.values.resize(std::size_t(nx) * ny);
  for (int y = 0; y < ny; ++y)
    for (int x = 0; x < nx; ++x) g.values[std::size_t(y) * nx + x] = f(x, y);
  return g;
}

// Streaks along the director theta(x, y) (pixel coordinates): line-integral
// convolution of seeded white noise, i.e. the mean of the noise (bilinear)
// over the streamline of the director through each pixel, `half_length`
// pixels each way in steps of half a pixel, the direction kept continuous
// along the line.
inline io::GreyImage streak_image(int nx, int ny, const std::function<double(double, double)>& theta,
                                  double half_length, unsigned seed) {
  std::mt19937 rng(seed);
  std::vector<double> noise(std::size_t(nx) * ny);
  for (double& v : noise) v = double(rng()) / 4294967296.0;
  auto sample = [&](double x, double y) {
    x = std::clamp(x, 0.0, nx - 1.0);
    y = std::clamp(y, 0.0, ny - 1.0);
    const int i = std::min(int(x), nx - 2), j = std::min(int(y), ny - 2);
    const double u = x - i, v = y - j;
    auto at = [&](int a, int b) { return noise[std::size_t(b) * nx + a]; };
    return (1 - v) * ((1 - u) * at(i, j) + u * at(i + 1, j)) + v * ((1 - u) * at(i, j + 1) + u * at(i + 1, j + 1));
  };
  const double step = 0.5;
  const int n_steps = int(std::lround(half_length / step));
  return grey_image(nx, ny, [&](double x0, double y0) {
    double sum = sample(x0, y0);
    int n = 1;
    for (int dir : {1, -1}) {
      double x = x0, y = y0;
      double t0 = theta(x0, y0);
      double dx = dir * std::cos(t0), dy = dir * std::sin(t0);
      for (int s = 0; s < n_steps; ++s) {
        const double t = theta(x, y);
        double ex = std::cos(t), ey = std::sin(t);
        if (ex * dx + ey * dy < 0) ex = -ex, ey = -ey;  // a director has no sign
        dx = ex, dy = ey;
        x += step * dx, y += step * dy;
        sum += sample(x, y);
        ++n;
      }
    }
    return sum / n;
  });
}

// Cell outlines of a label image as a grey-level image: 1 on every labelled
// pixel with a 4-neighbour of another value (inside the image), else 0 -
// what a membrane stain looks like after a segmentation, without the noise.
inline io::GreyImage outline_image(const io::LabelImage& labels) {
  const int nx = labels.nx, ny = labels.ny;
  return grey_image(nx, ny, [&](double xd, double yd) {
    const int x = int(xd), y = int(yd);
    const std::uint32_t l = labels.at(x, y);
    if (l == 0) return 0.0;
    const int nb[4][2] = {{x - 1, y}, {x + 1, y}, {x, y - 1}, {x, y + 1}};
    for (const auto& q : nb)
      if (q[0] >= 0 && q[1] >= 0 && q[0] < nx && q[1] < ny && labels.at(q[0], q[1]) != l) return 1.0;
    return 0.0;
  });
}

struct SparseTissue {
  io::LabelImage image;
  double coverage = 0;  // labelled pixels / all pixels
};

// Ellipses (semi-axes a, b pixels) on a hexagonal lattice of spacing `d`, long
// axes along theta of `put`; cells whose centre lies outside [x_lo, x_hi) are
// left out (an empty region).
inline SparseTissue sparse_tissue(int nx, int ny, double d, double a, double b, const std::vector<PointDefect>& put,
                                  double x_lo = -1e9, double x_hi = 1e9) {
  SparseTissue t;
  t.image.nx = nx;
  t.image.ny = ny;
  t.image.labels.assign(std::size_t(nx) * ny, 0);
  const auto sites = hex_sites(nx, ny, d, d / 2, d / 2);
  std::uint32_t label = 0;
  for (const auto& s : sites) {
    if (s[0] < x_lo || s[0] >= x_hi) continue;
    const double th = director_angle(put, 0.0, s[0], s[1]);
    ++label;
    const int r = int(std::ceil(a)) + 1;
    for (int y = int(s[1]) - r; y <= int(s[1]) + r; ++y)
      for (int x = int(s[0]) - r; x <= int(s[0]) + r; ++x) {
        if (x < 0 || y < 0 || x >= nx || y >= ny) continue;
        const double dx = x - s[0], dy = y - s[1];
        const double u = dx * std::cos(th) + dy * std::sin(th);
        const double v = -dx * std::sin(th) + dy * std::cos(th);
        if ((u / a) * (u / a) + (v / b) * (v / b) <= 1) t.image.labels[std::size_t(y) * nx + x] = label;
      }
  }
  long n = 0;
  for (auto l : t.image.labels) n += l != 0;
  t.coverage = double(n) / double(t.image.labels.size());
  return t;
}

}  // namespace cellfield::synth
