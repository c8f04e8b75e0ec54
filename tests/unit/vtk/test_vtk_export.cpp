// VTK export: the writers of cellfield::vtk read back with VTK's own XML
// readers, and `cellfield export-vtk` end to end on a small simulation and on a
// label movie (point and cell counts, every array present with its length,
// and the numbers tied to the trajectory / the input labels).
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <vtkCellArray.h>
#include <vtkCell.h>
#include <vtkCellData.h>
#include <vtkCellType.h>
#include <vtkType.h>
#include <vtkDataArray.h>
#include <vtkImageData.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkPolyData.h>
#include <vtkXMLImageDataReader.h>
#include <vtkXMLPolyDataReader.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "cellfield/io/error.hpp"
#include "cellfield/io/frame_source.hpp"
#include "cellfield/io/label_image.hpp"
#include "cellfield/io/vtk.hpp"
#include "synthetic.hpp"
#include "temp_dir.hpp"
#include "e2e/run_cli.hpp"

namespace fs = std::filesystem;
using cellfield::synth::TempDir;
namespace cfvtk = cellfield::io::vtk;

namespace {

using Result = cellfield::test::CliResult;
Result run(const std::string& args) { return cellfield::test::run_cli(args); }

vtkSmartPointer<vtkImageData> read_vti(const std::string& path) {
  vtkNew<vtkXMLImageDataReader> r;
  r->SetFileName(path.c_str());
  r->Update();
  EXPECT_EQ(r->GetErrorCode(), 0) << path;
  return r->GetOutput();
}

vtkSmartPointer<vtkPolyData> read_vtp(const std::string& path) {
  vtkNew<vtkXMLPolyDataReader> r;
  r->SetFileName(path.c_str());
  r->Update();
  EXPECT_EQ(r->GetErrorCode(), 0) << path;
  return r->GetOutput();
}

// Exactly these arrays (name -> components), each with n tuples.
void expect_arrays(vtkDataSetAttributes* attrs, const std::map<std::string, int>& expected, vtkIdType n,
                   const std::string& what) {
  ASSERT_NE(attrs, nullptr) << what;
  std::set<std::string> names;
  for (int i = 0; i < attrs->GetNumberOfArrays(); ++i) names.insert(attrs->GetArrayName(i));
  std::set<std::string> want;
  for (const auto& [name, comps] : expected) want.insert(name);
  EXPECT_EQ(names, want) << what;
  for (const auto& [name, comps] : expected) {
    vtkDataArray* a = attrs->GetArray(name.c_str());
    ASSERT_NE(a, nullptr) << what << ": " << name;
    EXPECT_EQ(a->GetNumberOfComponents(), comps) << what << ": " << name;
    EXPECT_EQ(a->GetNumberOfTuples(), n) << what << ": " << name;
  }
}

double value(vtkDataSetAttributes* attrs, const char* name, vtkIdType i, int c = 0) {
  return attrs->GetArray(name)->GetComponent(i, c);
}

struct PvdEntry {
  double time;
  int part;
  std::string file;
};
std::vector<PvdEntry> read_pvd(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string text = ss.str();
  EXPECT_NE(text.find("<VTKFile type=\"Collection\""), std::string::npos) << path;
  std::vector<PvdEntry> out;
  const std::regex re(R"re(<DataSet timestep="([^"]*)" group="" part="(\d+)" name="[^"]*" file="([^"]*)"/>)re");
  for (auto it = std::sregex_iterator(text.begin(), text.end(), re); it != std::sregex_iterator(); ++it)
    out.push_back({std::stod((*it)[1]), std::stoi((*it)[2]), (*it)[3]});
  return out;
}

const std::map<std::string, int> kFieldArrays = {{"phi_sum", 1},  {"label", 1},    {"S11", 1},      {"S12", 1},
                                                 {"order", 1},    {"director", 3}, {"coverage", 1}, {"valid", 1},
                                                 {"velocity", 3}, {"speed", 1},    {"vorticity", 1}};
const std::map<std::string, int> kCellArrays = {{"label", 1},     {"track", 1},        {"q", 1},           {"area", 1},
                                                {"perimeter", 1}, {"aspect_ratio", 1}, {"orientation", 1}, {"S11", 1},
                                                {"S12", 1},       {"psi6", 1},         {"on_border", 1},   {"speed", 1},
                                                {"velocity", 3},  {"long_axis", 3},    {"polarity", 3}};
const std::map<std::string, int> kDefectArrays = {{"charge", 1}, {"axis", 1}, {"axis_vector", 3}};

// Checks one exported frame against the frame it came from; returns the number
// of defects.
void check_frame(const cellfield::io::Frame& f, const fs::path& dir, const std::string& stem, bool simulation) {
  const std::size_t n = f.cells.size();
  // Image data.
  auto img = read_vti((dir / ("frames/fields_" + stem + ".vti")).string());
  int dims[3];
  img->GetDimensions(dims);
  EXPECT_EQ(dims[0], f.grid.nx);
  EXPECT_EQ(dims[1], f.grid.ny);
  EXPECT_EQ(dims[2], 1);
  EXPECT_NEAR(img->GetSpacing()[0], f.grid.h, 1e-12);
  expect_arrays(img->GetPointData(), kFieldArrays, f.grid.size(), "fields " + stem);
  std::set<int> labels;
  double phi_sum = 0;
  for (vtkIdType k = 0; k < f.grid.size(); ++k) {
    const int l = int(value(img->GetPointData(), "label", k));
    if (l >= 0) labels.insert(l);
    phi_sum += value(img->GetPointData(), "phi_sum", k);
  }
  EXPECT_EQ(labels.size(), n) << "every cell owns grid points in the label map";

  // Centres: one vertex per cell.
  auto centres = read_vtp((dir / ("frames/centres_" + stem + ".vtp")).string());
  EXPECT_EQ(centres->GetNumberOfPoints(), vtkIdType(n));
  EXPECT_EQ(centres->GetNumberOfVerts(), vtkIdType(n));
  EXPECT_EQ(centres->GetNumberOfPolys(), 0);
  expect_arrays(centres->GetPointData(), kCellArrays, vtkIdType(n), "centres " + stem);
  double area = 0;
  std::map<int, int> q_of;
  for (std::size_t i = 0; i < n; ++i) {
    auto* pd = centres->GetPointData();
    EXPECT_EQ(int(value(pd, "label", vtkIdType(i))), f.cells[i].label);
    area += value(pd, "area", vtkIdType(i));
    q_of[f.cells[i].label] = int(value(pd, "q", vtkIdType(i)));
    if (simulation) {  // the trajectory's own velocities; NaN (unknown) in frame 0
      for (int d = 0; d < 2; ++d) {
        if (f.step == 0) {
          EXPECT_TRUE(std::isnan(f.cells[i].velocity[d]));
          EXPECT_TRUE(std::isnan(value(pd, "velocity", vtkIdType(i), d)));
        } else {
          EXPECT_DOUBLE_EQ(value(pd, "velocity", vtkIdType(i), d), f.cells[i].velocity[d]);
        }
      }
    }
    const double* p = centres->GetPoint(vtkIdType(i));
    EXPECT_GE(p[0], -1e-9);
    EXPECT_LE(p[0], f.grid.lx());
  }
  // The sum field integrates to the total cell area (same phit).
  EXPECT_NEAR(phi_sum * f.grid.h * f.grid.h, area, 1e-9 * area);

  // Contours: polygons only, at least one per cell, attributes per polygon.
  auto cells = read_vtp((dir / ("frames/cells_" + stem + ".vtp")).string());
  const vtkIdType np = cells->GetNumberOfPolys();
  EXPECT_GE(np, vtkIdType(n));
  EXPECT_EQ(cells->GetNumberOfCells(), np);
  EXPECT_GT(cells->GetNumberOfPoints(), 3 * np);
  expect_arrays(cells->GetCellData(), kCellArrays, np, "cells " + stem);
  std::set<int> owners;
  for (vtkIdType c = 0; c < np; ++c) {
    const int l = int(value(cells->GetCellData(), "label", c));
    owners.insert(l);
    EXPECT_EQ(int(value(cells->GetCellData(), "q", c)), q_of[l]);
  }
  EXPECT_EQ(owners.size(), n);

  // Defects: vertices with charge +-1/2 and an axis.
  auto defects = read_vtp((dir / ("frames/defects_" + stem + ".vtp")).string());
  const vtkIdType nd = defects->GetNumberOfPoints();
  EXPECT_EQ(defects->GetNumberOfVerts(), nd);
  expect_arrays(defects->GetPointData(), kDefectArrays, nd, "defects " + stem);
  for (vtkIdType d = 0; d < nd; ++d) {
    const double c = value(defects->GetPointData(), "charge", d);
    EXPECT_TRUE(c == 0.5 || c == -0.5 || c == 1 || c == -1) << c;
  }
}

void check_collection(const fs::path& dir, const cellfield::io::FrameSource& src) {
  const auto all = read_pvd((dir / "cellfield.pvd").string());
  ASSERT_EQ(all.size(), std::size_t(4 * src.n_frames()));
  for (std::size_t e = 0; e < all.size(); ++e) {
    EXPECT_EQ(all[e].part, int(e % 4));
    EXPECT_TRUE(fs::exists(dir / all[e].file)) << all[e].file;
    EXPECT_DOUBLE_EQ(all[e].time, src.read(int(e / 4)).time);
  }
  for (const char* one : {"fields.pvd", "cells.pvd", "centres.pvd", "defects.pvd"})
    EXPECT_EQ(read_pvd((dir / one).string()).size(), std::size_t(src.n_frames())) << one;
}

}  // namespace

TEST(VtkWriters, ImageDataRoundTrip) {
  TempDir tmp;
  cfvtk::ImageData img;
  img.grid = {5, 3, 0.5, true};
  cfvtk::Array a{"a", 1, {}}, v{"v", 3, {}};
  for (int k = 0; k < 15; ++k) {
    a.values.push_back(k);
    v.values.insert(v.values.end(), {double(k), -double(k), std::nan("")});
  }
  img.point_data = {a, v};
  cfvtk::write_image_data(img, tmp.file("x.vti"), cfvtk::Precision::float64);
  // Nothing but the file itself (no temporary left behind).
  EXPECT_EQ(std::distance(fs::directory_iterator(tmp.path()), fs::directory_iterator()), 1);
  auto r = read_vti(tmp.file("x.vti"));
  int dims[3];
  r->GetDimensions(dims);
  EXPECT_EQ(dims[0], 5);
  EXPECT_EQ(dims[1], 3);
  EXPECT_DOUBLE_EQ(r->GetSpacing()[1], 0.5);
  expect_arrays(r->GetPointData(), {{"a", 1}, {"v", 3}}, 15, "roundtrip");
  // Point (ix, iy) = (3, 2) is tuple 2 * 5 + 3, at (1.5, 1.0).
  const vtkIdType id = r->FindPoint(1.5, 1.0, 0.0);
  EXPECT_EQ(id, 13);
  EXPECT_EQ(value(r->GetPointData(), "a", id), 13.0);
  EXPECT_EQ(value(r->GetPointData(), "v", id, 1), -13.0);
  EXPECT_TRUE(std::isnan(value(r->GetPointData(), "v", id, 2)));
}

TEST(VtkWriters, PolyDataRoundTrip) {
  TempDir tmp;
  cfvtk::PolyData p;
  p.points = {{0, 0}, {1, 0}, {1, 1}, {0, 1}, {5, 5}};
  p.polygons = {{0, 1, 2, 3}};
  p.vertices = {4};
  p.point_data = {{"pid", 1, {0, 1, 2, 3, 4}}};
  p.cell_data = {{"cid", 1, {10, 20}}, {"vec", 3, {1, 2, 0, 3, 4, 0}}};
  cfvtk::write_poly_data(p, tmp.file("p.vtp"));
  auto r = read_vtp(tmp.file("p.vtp"));
  EXPECT_EQ(r->GetNumberOfPoints(), 5);
  EXPECT_EQ(r->GetNumberOfPolys(), 1);
  EXPECT_EQ(r->GetNumberOfVerts(), 1);
  expect_arrays(r->GetPointData(), {{"pid", 1}}, 5, "points");
  expect_arrays(r->GetCellData(), {{"cid", 1}, {"vec", 3}}, 2, "cells");
  // Cell data in VTK's order: the vertex first, then the polygon.
  EXPECT_EQ(r->GetCellType(0), VTK_VERTEX);
  EXPECT_NE(r->GetCellType(1), VTK_VERTEX);  // a 4-point polygon reads back as VTK_QUAD
  EXPECT_EQ(value(r->GetCellData(), "cid", 0), 10.0);
  EXPECT_EQ(r->GetCell(1)->GetNumberOfPoints(), 4);
}

TEST(VtkWriters, RefusesMismatchedArrays) {
  TempDir tmp;
  cfvtk::ImageData img;
  img.grid = {4, 4, 1.0, true};
  img.point_data = {{"short", 1, {1, 2, 3}}};
  try {
    cfvtk::write_image_data(img, tmp.file("bad.vti"));
    FAIL() << "no error";
  } catch (const cellfield::Error& e) {
    EXPECT_NE(std::string(e.what()).find("'short'"), std::string::npos) << e.what();
  }
  cfvtk::PolyData p;
  p.points = {{0, 0}};
  p.vertices = {3};
  EXPECT_THROW(cfvtk::write_poly_data(p, tmp.file("bad.vtp")), cellfield::Error);
}

TEST(ExportVtk, SimulationTrajectory) {
  TempDir tmp;
  {
    std::ofstream(tmp.file("small.toml"))
        << "[domain]\nlx = 24.0\nly = 24.0\n[numerics]\npatch_size = 64\n[init]\nn_cells = 9\n"
           "packing = 0.6\nrelax_time = 0.0\n[physics]\nv0 = 1.0\n[run]\nt_end = 0.5\n"
           "[output]\ndt = 0.25\n";
  }
  const auto r = run("run " + tmp.file("small.toml") + " --out " + tmp.file("run") + " -q --threads 1");
  ASSERT_EQ(r.code, 0) << r.output;
  // float64, so that the velocities compare exactly with the trajectory's.
  const auto e =
      run("export-vtk " + tmp.file("run/trajectory.h5") + " --out " + tmp.file("vtk") + " --precision double");
  ASSERT_EQ(e.code, 0) << e.output;
  const auto src = cellfield::io::open_frame_source(tmp.file("run/trajectory.h5"));
  ASSERT_EQ(src->n_frames(), 3);
  check_collection(tmp.path() / "vtk", *src);
  for (int k = 0; k < src->n_frames(); ++k)
    check_frame(src->read(k), tmp.path() / "vtk", fmt::format("{:05d}", k), true);

  // The default, float32: every value is the float64 export's rounded to
  // float (bit for bit, NaN where NaN), and the files are smaller.
  const auto f = run("export-vtk " + tmp.file("run/trajectory.h5") + " --out " + tmp.file("vtk32"));
  ASSERT_EQ(f.code, 0) << f.output;
  std::uintmax_t bytes64 = 0, bytes32 = 0;
  for (int k = 0; k < src->n_frames(); ++k) {
    const std::string stem = fmt::format("{:05d}", k);
    for (const char* kind : {"fields", "cells", "centres", "defects"}) {
      const std::string name =
          fmt::format("frames/{}_{}.{}", kind, stem, kind == std::string("fields") ? "vti" : "vtp");
      bytes64 += fs::file_size(tmp.path() / "vtk" / name);
      bytes32 += fs::file_size(tmp.path() / "vtk32" / name);
      std::ifstream in(tmp.path() / "vtk32" / name);
      std::string head(400, '\0');
      in.read(head.data(), 400);
      EXPECT_NE(head.find("compressor=\"vtkZLibDataCompressor\""), std::string::npos) << name;
    }
    auto a = read_vti((tmp.path() / "vtk" / ("frames/fields_" + stem + ".vti")).string());
    auto b = read_vti((tmp.path() / "vtk32" / ("frames/fields_" + stem + ".vti")).string());
    auto* pa = a->GetPointData();
    auto* pb = b->GetPointData();
    ASSERT_EQ(pa->GetNumberOfArrays(), pb->GetNumberOfArrays());
    for (int i = 0; i < pa->GetNumberOfArrays(); ++i) {
      vtkDataArray* x = pa->GetArray(i);
      vtkDataArray* y = pb->GetArray(x->GetName());
      ASSERT_NE(y, nullptr) << x->GetName();
      EXPECT_EQ(x->GetDataType(), VTK_DOUBLE) << x->GetName();
      EXPECT_EQ(y->GetDataType(), VTK_FLOAT) << x->GetName();
      ASSERT_EQ(x->GetNumberOfValues(), y->GetNumberOfValues());
      for (vtkIdType v = 0; v < x->GetNumberOfValues(); ++v) {
        const double d = x->GetComponent(v / x->GetNumberOfComponents(), int(v % x->GetNumberOfComponents()));
        const double g = y->GetComponent(v / y->GetNumberOfComponents(), int(v % y->GetNumberOfComponents()));
        if (std::isnan(d))
          ASSERT_TRUE(std::isnan(g)) << x->GetName() << " " << v;
        else
          ASSERT_EQ(g, double(float(d))) << x->GetName() << " " << v;
      }
    }
  }
  // Half the bytes before compression; docs/vtk.md gives the sizes measured
  // on a 334 x 334 frame (4.1 MB against 8.4 MB).
  EXPECT_LT(double(bytes32), 0.7 * double(bytes64)) << bytes32 << " vs " << bytes64;
}

TEST(ExportVtk, LabelMovie) {
  TempDir tmp;
  // Two frames of a 3 x 3 square grid, the second shifted by one pixel in x and y.
  std::vector<cellfield::io::LabelImage> frames(2, cellfield::synth::square_grid(3, 3, 8, 1, 2));
  std::fill(frames[1].labels.begin(), frames[1].labels.end(), 0u);
  const int nx = frames[0].nx;
  for (int y = 0; y + 1 < frames[0].ny; ++y)
    for (int x = 0; x + 1 < nx; ++x)
      frames[1].labels[std::size_t(y + 1) * nx + x + 1] = frames[0].labels[std::size_t(y) * nx + x];
  cellfield::io::write_label_tiff(tmp.file("movie.tif"), frames);
  const auto e = run("export-vtk " + tmp.file("movie.tif") + " --pixel-size 0.5 --out " + tmp.file("vtk"));
  ASSERT_EQ(e.code, 0) << e.output;
  cellfield::io::ImageOptions opts;
  opts.pixel_size = 0.5;
  const auto src = cellfield::io::open_frame_source(tmp.file("movie.tif"), opts);
  ASSERT_EQ(src->n_frames(), 2);
  check_collection(tmp.path() / "vtk", *src);
  for (int k = 0; k < 2; ++k) {
    const auto f = src->read(k);
    ASSERT_EQ(f.cells.size(), 9u);
    const std::string stem = fmt::format("{:05d}", k);
    check_frame(f, tmp.path() / "vtk", stem, false);
    // The label map is the input image (background -1).
    auto img = read_vti((tmp.path() / "vtk" / ("frames/fields_" + stem + ".vti")).string());
    for (vtkIdType p = 0; p < f.grid.size(); ++p) {
      const auto l = frames[std::size_t(k)].labels[std::size_t(p)];
      ASSERT_EQ(value(img->GetPointData(), "label", p), l == 0 ? -1.0 : double(l)) << "pixel " << p;
    }
  }
  // Second frame: every cell moved by one pixel (0.5) in x and y over one frame interval.
  auto centres = read_vtp((tmp.path() / "vtk/frames/centres_00001.vtp").string());
  for (vtkIdType i = 0; i < 9; ++i) {
    EXPECT_NEAR(value(centres->GetPointData(), "velocity", i, 0), 0.5, 1e-9);
    EXPECT_NEAR(value(centres->GetPointData(), "velocity", i, 1), 0.5, 1e-9);
  }
}

TEST(ExportVtk, FrameSelection) {
  // --first-frame 1 of the two-frame movie: one frame, numbered 0, which is
  // the input's second image.
  TempDir tmp;
  std::vector<cellfield::io::LabelImage> frames(2, cellfield::synth::square_grid(3, 3, 8, 1, 2));
  std::fill(frames[1].labels.begin(), frames[1].labels.begin() + frames[1].nx, 0u);  // row 0 cleared
  cellfield::io::write_label_tiff(tmp.file("movie.tif"), frames);
  const auto e = run("export-vtk " + tmp.file("movie.tif") + " --first-frame 1 --out " + tmp.file("vtk"));
  ASSERT_EQ(e.code, 0) << e.output;
  EXPECT_TRUE(fs::exists(tmp.path() / "vtk/frames/fields_00000.vti"));
  EXPECT_FALSE(fs::exists(tmp.path() / "vtk/frames/fields_00001.vti"));
  auto img = read_vti((tmp.path() / "vtk/frames/fields_00000.vti").string());
  for (vtkIdType p = 0; p < vtkIdType(frames[1].labels.size()); ++p) {
    const auto l = frames[1].labels[std::size_t(p)];
    ASSERT_EQ(value(img->GetPointData(), "label", p), l == 0 ? -1.0 : double(l)) << "pixel " << p;
  }
  EXPECT_NE(run("export-vtk " + tmp.file("movie.tif") + " --first-frame 2 --out " + tmp.file("v2")).code, 0);
}

TEST(ExportVtk, MissingInputIsAnInputError) {
  const auto e = run("export-vtk /nonexistent/trajectory.h5 --out /tmp/cf_vtk_none");
  EXPECT_NE(e.code, 0);
  EXPECT_NE(e.output.find("/nonexistent/trajectory.h5"), std::string::npos) << e.output;
}
