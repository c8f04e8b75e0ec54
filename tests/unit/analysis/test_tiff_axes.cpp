// TIFF stacks whose ImageJ or OME metadata give their axes: T pages are
// frames, a Z (or channel) axis is refused with a clear message instead of
// being analysed as a time series. Files are written with libtiff, with the
// ImageDescription text Fiji and OME-TIFF writers put on the first page.
#include <gtest/gtest.h>
#include <tiffio.h>

#include <cstdint>
#include <string>
#include <vector>

#include "cellfield/io/error.hpp"
#include "cellfield/io/frame_source.hpp"
#include "cellfield/io/label_image.hpp"
#include "synthetic.hpp"
#include "temp_dir.hpp"

using namespace cellfield;

namespace {

// `pages` copies of a 4 x 3 square grid (16-bit), `description` on page 0.
void write_stack(const std::string& path, int pages, const std::string& description) {
  const io::LabelImage img = synth::square_grid(4, 3, 8, 1);
  TIFF* t = TIFFOpen(path.c_str(), "w");
  ASSERT_NE(t, nullptr);
  for (int p = 0; p < pages; ++p) {
    TIFFSetField(t, TIFFTAG_IMAGEWIDTH, std::uint32_t(img.nx));
    TIFFSetField(t, TIFFTAG_IMAGELENGTH, std::uint32_t(img.ny));
    TIFFSetField(t, TIFFTAG_BITSPERSAMPLE, 16);
    TIFFSetField(t, TIFFTAG_SAMPLESPERPIXEL, 1);
    TIFFSetField(t, TIFFTAG_SAMPLEFORMAT, SAMPLEFORMAT_UINT);
    TIFFSetField(t, TIFFTAG_PHOTOMETRIC, PHOTOMETRIC_MINISBLACK);
    TIFFSetField(t, TIFFTAG_PLANARCONFIG, PLANARCONFIG_CONTIG);
    TIFFSetField(t, TIFFTAG_ROWSPERSTRIP, std::uint32_t(img.ny));
    if (p == 0 && !description.empty()) TIFFSetField(t, TIFFTAG_IMAGEDESCRIPTION, description.c_str());
    if (pages > 1) {
      TIFFSetField(t, TIFFTAG_SUBFILETYPE, FILETYPE_PAGE);
      TIFFSetField(t, TIFFTAG_PAGENUMBER, std::uint16_t(p), std::uint16_t(pages));
    }
    std::vector<std::uint16_t> row(std::size_t(img.nx));
    for (int y = 0; y < img.ny; ++y) {
      for (int x = 0; x < img.nx; ++x) row[std::size_t(x)] = std::uint16_t(img.at(x, y) ? img.at(x, y) + p : 0);
      TIFFWriteScanline(t, row.data(), std::uint32_t(y), 0);
    }
    TIFFWriteDirectory(t);
  }
  TIFFClose(t);
}

std::string imagej(const std::string& axes) {
  return "ImageJ=1.54f\nimages=6\n" + axes + "\nhyperstack=true\nunit=micron\nloop=false\n";
}

std::string ome(int c, int z, int t) {
  return "<?xml version=\"1.0\" encoding=\"UTF-8\"?><OME "
         "xmlns=\"http://www.openmicroscopy.org/Schemas/OME/2016-06\">"
         "<Image ID=\"Image:0\"><Pixels ID=\"Pixels:0\" "
         "DimensionOrder=\"XYCZT\" Type=\"uint16\" "
         "SizeX=\"35\" SizeY=\"26\" SizeC=\"" +
         std::to_string(c) + "\" SizeZ=\"" + std::to_string(z) + "\" SizeT=\"" + std::to_string(t) +
         "\" PhysicalSizeX=\"0.65\"></Pixels></Image></OME>";
}

std::string error_of(const std::string& path) {
  try {
    io::LabelStack s(path);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(TiffAxes, ImageJZStackIsRefused) {
  synth::TempDir tmp;
  const std::string p = tmp.file("zstack.tif");
  write_stack(p, 5, imagej("slices=5"));
  const std::string e = error_of(p);
  EXPECT_NE(e.find("is a z-stack (ImageJ metadata: 5 z-slices)"), std::string::npos) << e;
  EXPECT_NE(e.find("Z Project"), std::string::npos) << e;
  // A hyperstack of 2 slices x 3 time points too.
  write_stack(tmp.file("zt.tif"), 6, imagej("slices=2\nframes=3"));
  EXPECT_NE(error_of(tmp.file("zt.tif")).find("2 z-slices x 3 time points"), std::string::npos);
  // Channels are not labels either.
  write_stack(tmp.file("c.tif"), 2, imagej("channels=2"));
  EXPECT_NE(error_of(tmp.file("c.tif")).find("2 channels"), std::string::npos);
}

TEST(TiffAxes, ImageJTimeSeriesIsFrames) {
  synth::TempDir tmp;
  const std::string p = tmp.file("movie.tif");
  write_stack(p, 4, imagej("slices=1\nframes=4"));
  io::LabelStack s(p);
  EXPECT_EQ(s.info().n_frames, 4);
  EXPECT_EQ(s.info().axes, "ImageJ");
  const auto src = io::open_frame_source(p, {});
  ASSERT_EQ(src->n_frames(), 4);
  EXPECT_EQ(src->read(3).cells.front().label,
            4);  // labels shifted by the page index
  // Metadata that contradict the page count are refused.
  write_stack(tmp.file("short.tif"), 3, imagej("frames=4"));
  EXPECT_NE(error_of(tmp.file("short.tif")).find("4 time points but the file has 3 pages"), std::string::npos);
}

TEST(TiffAxes, OmeZStackIsRefusedAndTimeSeriesRead) {
  synth::TempDir tmp;
  write_stack(tmp.file("z.ome.tif"), 5, ome(1, 5, 1));
  const std::string e = error_of(tmp.file("z.ome.tif"));
  EXPECT_NE(e.find("is a z-stack (OME metadata: 5 z-slices)"), std::string::npos) << e;
  write_stack(tmp.file("t.ome.tif"), 3, ome(1, 1, 3));
  io::LabelStack s(tmp.file("t.ome.tif"));
  EXPECT_EQ(s.info().n_frames, 3);
  EXPECT_EQ(s.info().axes, "OME");
}

TEST(TiffAxes, NoMetadataPagesAreFrames) {
  synth::TempDir tmp;
  write_stack(tmp.file("plain.tif"), 3, "");
  write_stack(tmp.file("other.tif"), 3, "acquired with a microscope");
  for (const char* f : {"plain.tif", "other.tif"}) {
    io::LabelStack s(tmp.file(f));
    EXPECT_EQ(s.info().n_frames, 3) << f;
    EXPECT_EQ(s.info().axes, "") << f;
  }
}
