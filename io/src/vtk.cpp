#include "cellfield/io/vtk.hpp"

#include <fmt/format.h>
#include <vtkCellArray.h>
#include <vtkDoubleArray.h>
#include <vtkFloatArray.h>
#include <vtkLogger.h>
#include <vtkObject.h>
#include <vtkIdList.h>
#include <vtkImageData.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkCellData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkSmartPointer.h>
#include <vtkXMLImageDataWriter.h>
#include <vtkXMLPolyDataWriter.h>

#include <algorithm>

#include "cellfield/io/error.hpp"
#include "cellfield/io/table.hpp"

namespace cellfield::io::vtk {

namespace {

// VTK reports failures through its own logger (coloured, multi-line, on
// stderr); cellfield reports them itself, in one line.
void silence_vtk() {
  static const bool once = [] {
    vtkObject::GlobalWarningDisplayOff();
    vtkLogger::SetStderrVerbosity(vtkLogger::VERBOSITY_OFF);
    return true;
  }();
  (void)once;
}

vtkSmartPointer<vtkDataArray> to_vtk(const Array& a, std::size_t n_tuples, const std::string& path, const char* where,
                                     Precision precision) {
  if (a.name.empty() || a.components < 1 || a.values.size() != n_tuples * std::size_t(a.components))
    throw Error(fmt::format("{}: {} array '{}' has {} values, expected {} tuples x {} components", path, where, a.name,
                            a.values.size(), n_tuples, a.components),
                ExitCode::internal);
  vtkSmartPointer<vtkDataArray> v;
  if (precision == Precision::float64) {
    auto d = vtkSmartPointer<vtkDoubleArray>::New();
    d->SetNumberOfComponents(a.components);
    d->SetNumberOfTuples(vtkIdType(n_tuples));
    std::copy(a.values.begin(), a.values.end(), d->GetPointer(0));
    v = d;
  } else {
    auto f = vtkSmartPointer<vtkFloatArray>::New();
    f->SetNumberOfComponents(a.components);
    f->SetNumberOfTuples(vtkIdType(n_tuples));
    std::transform(a.values.begin(), a.values.end(), f->GetPointer(0), [](double x) { return float(x); });
    v = f;
  }
  v->SetName(a.name.c_str());
  return v;
}

// The XML goes to memory (appended raw binary, zlib-compressed blocks), then
// through write_file_atomic: a temporary name, renamed when complete, and a
// failed write reported with the system's reason.
template <class Writer>
void finish(Writer& w, const std::string& path) {
  w->SetWriteToOutputString(true);
  w->SetDataModeToAppended();
  w->SetEncodeAppendedData(false);
  w->SetCompressorTypeToZLib();
  if (w->Write() != 1 || w->GetErrorCode() != 0)
    throw Error(fmt::format("{}: VTK writer failed (error code {})", path, w->GetErrorCode()), ExitCode::runtime);
  write_file_atomic(path, w->GetOutputString());
}

std::string xml_escape(const std::string& s) {
  std::string o;
  for (char c : s) {
    switch (c) {
      case '&':
        o += "&amp;";
        break;
      case '<':
        o += "&lt;";
        break;
      case '>':
        o += "&gt;";
        break;
      case '"':
        o += "&quot;";
        break;
      default:
        o += c;
    }
  }
  return o;
}

}  // namespace

void write_image_data(const ImageData& image, const std::string& path, Precision precision) {
  silence_vtk();
  const Grid& g = image.grid;
  if (g.nx < 1 || g.ny < 1 || !(g.h > 0))
    throw Error(fmt::format("{}: invalid grid {}x{} h = {}", path, g.nx, g.ny, g.h), ExitCode::internal);
  vtkNew<vtkImageData> img;
  img->SetDimensions(g.nx, g.ny, 1);
  img->SetSpacing(g.h, g.h, g.h);
  img->SetOrigin(0, 0, 0);
  for (const Array& a : image.point_data)
    img->GetPointData()->AddArray(to_vtk(a, std::size_t(g.size()), path, "point", precision));
  vtkNew<vtkXMLImageDataWriter> w;
  w->SetInputData(img);
  vtkXMLImageDataWriter* wp = w;
  finish(wp, path);
}

void write_poly_data(const PolyData& poly, const std::string& path, Precision precision) {
  silence_vtk();
  vtkNew<vtkPoints> pts;
  if (precision == Precision::float64)
    pts->SetDataTypeToDouble();
  else
    pts->SetDataTypeToFloat();
  pts->SetNumberOfPoints(vtkIdType(poly.points.size()));
  for (std::size_t i = 0; i < poly.points.size(); ++i)
    pts->SetPoint(vtkIdType(i), poly.points[i][0], poly.points[i][1], 0.0);
  const auto check = [&](long id) {
    if (id < 0 || std::size_t(id) >= poly.points.size())
      throw Error(fmt::format("{}: point index {} out of {} points", path, id, poly.points.size()), ExitCode::internal);
  };
  vtkNew<vtkCellArray> polys, verts;
  for (const auto& loop : poly.polygons) {
    polys->InsertNextCell(vtkIdType(loop.size()));
    for (long id : loop) check(id), polys->InsertCellPoint(vtkIdType(id));
  }
  for (long id : poly.vertices) {
    check(id);
    const vtkIdType v = id;
    verts->InsertNextCell(1, &v);
  }
  vtkNew<vtkPolyData> pd;
  pd->SetPoints(pts);
  pd->SetPolys(polys);
  pd->SetVerts(verts);
  for (const Array& a : poly.point_data)
    pd->GetPointData()->AddArray(to_vtk(a, poly.points.size(), path, "point", precision));
  const std::size_t n_cells = poly.polygons.size() + poly.vertices.size();
  for (const Array& a : poly.cell_data) pd->GetCellData()->AddArray(to_vtk(a, n_cells, path, "cell", precision));
  vtkNew<vtkXMLPolyDataWriter> w;
  w->SetInputData(pd);
  vtkXMLPolyDataWriter* wp = w;
  finish(wp, path);
}

void write_collection(const std::vector<CollectionEntry>& entries, const std::string& path) {
  std::string s =
      "<?xml version=\"1.0\"?>\n"
      "<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n"
      "  <Collection>\n";
  for (const CollectionEntry& e : entries)
    s += fmt::format("    <DataSet timestep=\"{}\" group=\"\" part=\"{}\" name=\"{}\" file=\"{}\"/>\n", e.time, e.part,
                     xml_escape(e.name), xml_escape(e.file));
  s += "  </Collection>\n</VTKFile>\n";
  write_file_atomic(path, s);
}

}  // namespace cellfield::io::vtk
