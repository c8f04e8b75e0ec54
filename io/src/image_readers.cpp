// Pixel readers and writers for label images: TIFF, PNG, HDF5 datasets and
// folders of numbered images. LabelStack::read decodes a frame into uint32
// labels; any value that is not a non-negative integer below 2^32 is refused,
// because a label image carrying fractional values is an intensity image by
// mistake. LabelStack::read_values gives the same frame's values as doubles,
// unchecked, for grey-level and angle images.
#include <fmt/format.h>
#include <hdf5.h>
#include <png.h>
#include <tiffio.h>

#include <algorithm>
#include <cmath>
#include <csetjmp>
#include <cstdarg>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <limits>
#include <regex>
#include <type_traits>

#include "cellfield/io/error.hpp"
#include "cellfield/io/integer_types.hpp"
#include "cellfield/io/label_image.hpp"
#include "hdf5_util.hpp"
#include "npy.hpp"

namespace cellfield::io {

namespace fs = std::filesystem;

namespace detail {

std::uint32_t to_label(double v, const std::string& where) {
  if (!(v >= 0.0) || v > double(std::numeric_limits<std::uint32_t>::max()) || v != std::floor(v))
    throw InputError(
        fmt::format("{}: pixel value {} is not a label (labels are non-negative integers; "
                    "is this an intensity image rather than a segmentation?)",
                    where, v));
  return std::uint32_t(v);
}

}  // namespace detail

namespace {

// ---------------------------------------------------------------- common ----

enum class Container { tiff, png, hdf5, npy };

struct Entry {
  Container kind;
  std::string file;     // file on disk
  std::string dataset;  // HDF5 only
  int index = 0;        // TIFF page or HDF5 slice (-1: the dataset is 2-D)
};

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
  return s;
}

bool has_ext(const fs::path& p, std::initializer_list<const char*> exts) {
  const std::string e = lower(p.extension().string());
  for (const char* x : exts)
    if (e == x) return true;
  return false;
}

using detail::to_label;

// ------------------------------------------------------------------ TIFF ----

thread_local std::string tiff_last_error;

void tiff_error_handler(const char* module, const char* fmt_str, va_list ap) {
  char buf[512];
  std::vsnprintf(buf, sizeof buf, fmt_str, ap);
  tiff_last_error = module ? std::string(module) + ": " + buf : std::string(buf);
}

struct TiffHandle {
  TIFF* tif = nullptr;
  explicit TiffHandle(const std::string& path, const char* mode = "r") {
    TIFFSetErrorHandler(tiff_error_handler);
    TIFFSetWarningHandler(nullptr);  // unknown tags from microscopes are common and harmless
    tiff_last_error.clear();
    tif = TIFFOpen(path.c_str(), mode);
    if (!tif)
      throw InputError(
          fmt::format("cannot read TIFF '{}'{}", path, tiff_last_error.empty() ? "" : ": " + tiff_last_error));
  }
  ~TiffHandle() {
    if (tif) TIFFClose(tif);
  }
};

struct TiffPage {
  std::uint32_t w = 0, h = 0;
  std::uint16_t bits = 0, format = SAMPLEFORMAT_UINT, spp = 1;
};

TiffPage tiff_page_info(TIFF* tif, const std::string& where) {
  TiffPage p;
  TIFFGetField(tif, TIFFTAG_IMAGEWIDTH, &p.w);
  TIFFGetField(tif, TIFFTAG_IMAGELENGTH, &p.h);
  TIFFGetFieldDefaulted(tif, TIFFTAG_BITSPERSAMPLE, &p.bits);
  TIFFGetFieldDefaulted(tif, TIFFTAG_SAMPLEFORMAT, &p.format);
  TIFFGetFieldDefaulted(tif, TIFFTAG_SAMPLESPERPIXEL, &p.spp);
  if (p.w == 0 || p.h == 0) throw InputError(fmt::format("{}: empty image", where));
  if (p.spp != 1)
    throw InputError(
        fmt::format("{}: {} samples per pixel (colour or multi-channel, i.e. 3-D data where a 2-D label "
                    "image is expected)",
                    where, p.spp));
  const bool ok_int = (p.format == SAMPLEFORMAT_UINT || p.format == SAMPLEFORMAT_INT) &&
                      (p.bits == 1 || p.bits == 8 || p.bits == 16 || p.bits == 32 || p.bits == 64);
  const bool ok_float = p.format == SAMPLEFORMAT_IEEEFP && (p.bits == 32 || p.bits == 64);
  if (!ok_int && !ok_float)
    throw InputError(
        fmt::format("{}: unsupported TIFF pixel type ({} bits, sample format {})", where, p.bits, p.format));
  if (TIFFIsTiled(tif)) throw InputError(fmt::format("{}: tiled TIFF is not supported; save it with strips", where));
  return p;
}

// A decoded value of sample type T as pixel type P: labels (uint32) are
// checked (exact for unsigned types up to 32 bits), doubles are taken as
// they are.
template <class P, class T>
P to_pixel(T v, const std::string& where) {
  if constexpr (std::is_same_v<P, double>) {
    return double(v);
  } else if constexpr (std::is_same_v<T, std::uint8_t> || std::is_same_v<T, std::uint16_t> ||
                       std::is_same_v<T, std::uint32_t>) {
    return v;
  } else {
    return to_label(double(v), where);
  }
}

// Decodes one scanline of `p`'s type into pixels of type P.
template <class P>
void decode_row(const unsigned char* buf, const TiffPage& p, P* out, const std::string& where) {
  const std::uint32_t w = p.w;
  if (p.bits == 1) {
    for (std::uint32_t x = 0; x < w; ++x) out[x] = P((buf[x >> 3] >> (7 - (x & 7))) & 1u);
    return;
  }
  auto run = [&](auto tag) {
    using T = decltype(tag);
    for (std::uint32_t x = 0; x < w; ++x) {
      T v;
      std::memcpy(&v, buf + std::size_t(x) * sizeof(T), sizeof(T));
      out[x] = to_pixel<P>(v, where);
    }
  };
  if (p.format == SAMPLEFORMAT_IEEEFP) {
    if (p.bits == 32)
      run(float{});
    else
      run(double{});
  } else if (p.format == SAMPLEFORMAT_UINT) {
    with_integer_type<false>(p.bits / 8, run);
  } else {
    with_integer_type<true>(p.bits / 8, run);
  }
}

// Axes from the metadata microscopes write into the first page's
// ImageDescription: ImageJ ("ImageJ=...\nchannels=C\nslices=Z\nframes=T")
// and OME-XML (<Pixels SizeC= SizeZ= SizeT=>). 0 where not stated.
struct TiffAxes {
  std::string kind;  // "ImageJ", "OME" or "" (no axis metadata)
  long c = 0, z = 0, t = 0;
};

TiffAxes tiff_axes(TIFF* tif) {
  TiffAxes a;
  char* desc = nullptr;
  if (!TIFFGetField(tif, TIFFTAG_IMAGEDESCRIPTION, &desc) || !desc) return a;
  const std::string d(desc);
  std::smatch m;
  auto number = [&](const std::regex& re) {
    return std::regex_search(d, m, re) ? std::stol(m[1].str().substr(0, 12)) : 0L;
  };
  if (d.rfind("ImageJ=", 0) == 0) {
    a.kind = "ImageJ";
    a.c = number(std::regex(R"((?:^|\n)channels=(\d+))"));
    a.z = number(std::regex(R"((?:^|\n)slices=(\d+))"));
    a.t = number(std::regex(R"((?:^|\n)frames=(\d+))"));
  } else if (d.find("<OME") != std::string::npos &&
             std::regex_search(d, m, std::regex(R"(<(?:\w+:)?Pixels\b[^>]*>)"))) {
    a.kind = "OME";
    const std::string px = m[0];
    auto attr = [&](const char* name) {
      std::smatch mm;
      return std::regex_search(px, mm, std::regex(std::string("\\b") + name + R"re(\s*=\s*"(\d+)")re"))
                 ? std::stol(mm[1].str().substr(0, 12))
                 : 0L;
    };
    a.c = attr("SizeC");
    a.z = attr("SizeZ");
    a.t = attr("SizeT");
  }
  return a;
}

// Refuses stacks whose metadata give them a Z (or channel) axis: only T
// becomes frames.
void check_tiff_axes(const TiffAxes& a, const std::string& path, int pages) {
  if (a.kind.empty()) return;
  if (a.z > 1)
    throw InputError(
        fmt::format("'{}' is a z-stack ({} metadata: {} z-slices{}): cellfield analyses 2-D label images, "
                    "one per time point; segment a projection (e.g. Fiji's Image > Stacks > Z Project) or "
                    "the slice you want, and save it, or a time series of them, as labels",
                    path, a.kind, a.z, a.t > 1 ? fmt::format(" x {} time points", a.t) : std::string()));
  if (a.c > 1)
    throw InputError(
        fmt::format("'{}' has {} channels ({} metadata): a label image has one; save the label channel "
                    "alone",
                    path, a.c, a.kind));
  if (a.t > 1 && a.t != pages)
    throw InputError(
        fmt::format("'{}': {} metadata state {} time points but the file has {} pages", path, a.kind, a.t, pages));
}

int tiff_count_pages(const std::string& path) {
  TiffHandle t(path);
  int n = 0;
  do {
    ++n;
  } while (TIFFReadDirectory(t.tif));
  return n;
}

template <class P>
void tiff_read_page(TiffHandle& t, const std::string& path, int page, int n_pages, int* nx, int* ny,
                    std::vector<P>* out) {
  const std::string where = n_pages > 1 ? fmt::format("'{}' page {}", path, page) : fmt::format("'{}'", path);
  if (!TIFFSetDirectory(t.tif, tdir_t(page))) throw InputError(fmt::format("{}: cannot select page", where));
  const TiffPage p = tiff_page_info(t.tif, where);
  *nx = int(p.w);
  *ny = int(p.h);
  out->resize(std::size_t(p.w) * p.h);
  std::vector<unsigned char> buf(std::size_t(TIFFScanlineSize(t.tif)));
  for (std::uint32_t y = 0; y < p.h; ++y) {
    if (TIFFReadScanline(t.tif, buf.data(), y, 0) < 0)
      throw InputError(
          fmt::format("{}: corrupt data in row {}{}", where, y, tiff_last_error.empty() ? "" : ": " + tiff_last_error));
    decode_row(buf.data(), p, out->data() + std::size_t(y) * p.w, where);
  }
}

// ------------------------------------------------------------------- PNG ----

struct PngError {
  std::jmp_buf jmp;
  char msg[256] = {0};
};

void png_error_fn(png_structp png, png_const_charp msg) {
  auto* e = static_cast<PngError*>(png_get_error_ptr(png));
  std::snprintf(e->msg, sizeof e->msg, "%s", msg);
  std::longjmp(e->jmp, 1);
}
void png_warning_fn(png_structp, png_const_charp) {}

// Reads header (and pixels when `pixels` is non-null). Only plain C state lives
// between setjmp and longjmp.
void png_read(const std::string& path, int* w, int* h, std::vector<std::uint32_t>* pixels) {
  FILE* fp = std::fopen(path.c_str(), "rb");
  if (!fp) throw InputError(fmt::format("cannot open PNG '{}'", path));
  unsigned char sig[8];
  if (std::fread(sig, 1, 8, fp) != 8 || png_sig_cmp(sig, 0, 8)) {
    std::fclose(fp);
    throw InputError(fmt::format("'{}' is not a PNG file", path));
  }
  PngError err;
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, &err, png_error_fn, png_warning_fn);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  // volatile: modified between setjmp and a possible longjmp.
  unsigned char* volatile data = nullptr;
  png_bytep* volatile rows = nullptr;
  std::string problem;
  if (setjmp(err.jmp)) {
    problem = err.msg;
  } else {
    png_init_io(png, fp);
    png_set_sig_bytes(png, 8);
    png_read_info(png, info);
    const int ct = png_get_color_type(png, info);
    const int bd = png_get_bit_depth(png, info);
    *w = int(png_get_image_width(png, info));
    *h = int(png_get_image_height(png, info));
    if (ct != PNG_COLOR_TYPE_GRAY && ct != PNG_COLOR_TYPE_PALETTE) {
      problem = "colour PNG; a label image must be grey (8 or 16 bit) or palette-indexed";
    } else if (pixels) {
      if (bd < 8) png_set_packing(png);  // one byte per pixel, values unscaled
      png_read_update_info(png, info);
      const std::size_t rb = png_get_rowbytes(png, info);
      data = static_cast<unsigned char*>(std::malloc(rb * std::size_t(*h)));
      rows = static_cast<png_bytep*>(std::malloc(sizeof(png_bytep) * std::size_t(*h)));
      for (int y = 0; y < *h; ++y) rows[y] = data + rb * std::size_t(y);
      png_read_image(png, rows);
      pixels->resize(std::size_t(*w) * std::size_t(*h));
      for (int y = 0; y < *h; ++y)
        for (int x = 0; x < *w; ++x)
          (*pixels)[std::size_t(y) * *w + x] =
              bd == 16 ? (std::uint32_t(rows[y][2 * x]) << 8) | rows[y][2 * x + 1] : rows[y][x];
    }
  }
  png_destroy_read_struct(&png, &info, nullptr);
  std::free(data);
  std::free(rows);
  std::fclose(fp);
  if (!problem.empty()) throw InputError(fmt::format("cannot read PNG '{}': {}", path, problem));
}

// ------------------------------------------------------------------ HDF5 ----

// Silences the HDF5 error stack while in scope (we report our own message).
struct H5Quiet {
  H5E_auto2_t func = nullptr;
  void* data = nullptr;
  H5Quiet() {
    H5Eget_auto2(H5E_DEFAULT, &func, &data);
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  }
  ~H5Quiet() { H5Eset_auto2(H5E_DEFAULT, func, data); }
};

struct H5Dataset {
  hid_t file = -1, dset = -1, space = -1;
  std::vector<hsize_t> dims;
  bool is_float = false;
  H5Dataset(const std::string& path, const std::string& name) {
    H5Quiet quiet;
    file = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    if (file < 0) throw InputError(fmt::format("cannot open HDF5 file '{}'", path));
    dset = H5Dopen2(file, name.c_str(), H5P_DEFAULT);
    if (dset < 0) {
      close();
      throw InputError(fmt::format("HDF5 file '{}' has no dataset '{}'", path, name));
    }
    space = H5Dget_space(dset);
    const int rank = H5Sget_simple_extent_ndims(space);
    dims.resize(std::size_t(std::max(rank, 0)));
    H5Sget_simple_extent_dims(space, dims.data(), nullptr);
    const hid_t type = H5Dget_type(dset);
    const H5T_class_t cls = H5Tget_class(type);
    H5Tclose(type);
    if (cls != H5T_INTEGER && cls != H5T_FLOAT) {
      close();
      throw InputError(fmt::format("'{}:{}': dataset is not numeric", path, name));
    }
    is_float = cls == H5T_FLOAT;
    if (h5::compact_storage_too_small(dset)) {
      close();
      throw InputError(
          fmt::format("'{}:{}': dataset stores fewer bytes than its size needs (damaged file?)", path, name));
    }
    if (rank != 2 && rank != 3) {
      close();
      throw InputError(fmt::format(
          "'{}:{}': dataset has {} dimensions; expected 2 (one image) or 3 (time, row, column)", path, name, rank));
    }
  }
  void close() {
    if (space >= 0) H5Sclose(space);
    if (dset >= 0) H5Dclose(dset);
    if (file >= 0) H5Fclose(file);
    space = dset = file = -1;
  }
  ~H5Dataset() { close(); }
};

template <class P>
void hdf5_read_slice(const Entry& e, int* nx_out, int* ny_out, std::vector<P>* out) {
  H5Dataset d(e.file, e.dataset);
  H5Quiet quiet;
  const bool stack = d.dims.size() == 3;
  const hsize_t ny = d.dims[stack ? 1 : 0], nx = d.dims[stack ? 2 : 1];
  std::vector<hsize_t> start(d.dims.size(), 0), count = d.dims;
  if (stack) {
    start[0] = hsize_t(e.index);
    count[0] = 1;
  }
  H5Sselect_hyperslab(d.space, H5S_SELECT_SET, start.data(), nullptr, count.data(), nullptr);
  const hsize_t mdims[2] = {ny, nx};
  const hid_t mem = H5Screate_simple(2, mdims, nullptr);
  const std::string where =
      stack ? fmt::format("'{}:{}' frame {}", e.file, e.dataset, e.index) : fmt::format("'{}:{}'", e.file, e.dataset);
  *nx_out = int(nx);
  *ny_out = int(ny);
  out->resize(std::size_t(nx * ny));
  herr_t st;
  if (d.is_float) {
    std::vector<double> buf(out->size());
    st = H5Dread(d.dset, H5T_NATIVE_DOUBLE, mem, d.space, H5P_DEFAULT, buf.data());
    if (st >= 0)
      for (std::size_t i = 0; i < buf.size(); ++i) (*out)[i] = to_pixel<P>(buf[i], where);
  } else {
    std::vector<std::int64_t> buf(out->size());
    st = H5Dread(d.dset, H5T_NATIVE_INT64, mem, d.space, H5P_DEFAULT, buf.data());
    if (st >= 0)
      for (std::size_t i = 0; i < buf.size(); ++i) (*out)[i] = to_pixel<P>(buf[i], where);
  }
  H5Sclose(mem);
  if (st < 0) throw InputError(fmt::format("{}: cannot read dataset", where));
}

// Splits "file.h5:/path" when the part before the last ':' is an existing file.
bool split_hdf5(const std::string& input, std::string* file, std::string* dataset) {
  const auto pos = input.rfind(':');
  if (pos == std::string::npos || pos == 0) return false;
  const std::string f = input.substr(0, pos);
  std::error_code ec;
  if (!fs::is_regular_file(f, ec)) return false;
  *file = f;
  *dataset = input.substr(pos + 1);
  if (dataset->empty()) *dataset = "/";
  return true;
}

// Refuses a frame too large to read, before any pixel is decoded: the limit
// and the memory estimate are in the message so the user can decide.
void check_frame_size(std::int64_t w, std::int64_t h, std::int64_t max_pixels, const std::string& where) {
  if (w > std::numeric_limits<int>::max() || h > std::numeric_limits<int>::max() || w * h > max_pixels) {
    const double gib = double(w) * double(h) * kImageBytesPerPixel / double(1 << 30);
    throw InputError(
        fmt::format("{}: {} x {} pixels ({:.0f} Mpixel) exceed the limit of {} pixels per frame; reading and "
                    "analysing it would need about {:.1f} GiB of memory. Raise the limit with --max-pixels N "
                    "if the machine has that memory, or crop / downsample the image",
                    where, w, h, double(w) * double(h) / 1e6, max_pixels, gib));
  }
}

// --------------------------------------------------------------- folders ----

// Natural order of numbered files: by the last run of digits, then by name.
std::vector<fs::path> numbered_images(const fs::path& dir) {
  std::vector<fs::path> files;
  for (const auto& de : fs::directory_iterator(dir))
    if (de.is_regular_file() && has_ext(de.path(), {".tif", ".tiff", ".png"})) files.push_back(de.path());
  static const std::regex digits("([0-9]+)[^0-9]*$");
  auto number = [](const fs::path& p) -> long long {
    std::smatch m;
    const std::string s = p.filename().string();
    if (std::regex_search(s, m, digits)) return std::stoll(m[1].str());
    return -1;
  };
  std::sort(files.begin(), files.end(), [&](const fs::path& a, const fs::path& b) {
    const long long na = number(a), nb = number(b);
    if (na != nb) return na < nb;
    return a.filename() < b.filename();
  });
  return files;
}

void image_size(const Entry& e, int* w, int* h) {
  if (e.kind == Container::png) {
    png_read(e.file, w, h, nullptr);
  } else {
    TiffHandle t(e.file);
    const TiffPage p = tiff_page_info(t.tif, fmt::format("'{}'", e.file));
    *w = int(p.w);
    *h = int(p.h);
  }
}

}  // namespace

// ------------------------------------------------------------ LabelStack ----

struct LabelStack::Impl {
  // One entry per frame, except for an HDF5 time series: its one entry stands
  // for every slice (a damaged or sparse header may claim 2^31 of them, which
  // must not cost memory before anything is read).
  std::vector<Entry> entries;
  bool hdf5_stack = false;
  int tiff_pages = 1;  // pages of a single TIFF stack (for messages)
  npy::Header npy;     // a NumPy array
  // A TIFF stack stays open between reads (frames are read one after the other).
  mutable std::unique_ptr<TiffHandle> tiff;
  mutable std::string tiff_file;
};

LabelStack::LabelStack(const std::string& input, std::int64_t max_pixels) : impl_(std::make_unique<Impl>()) {
  std::error_code ec;
  std::string h5file, h5set;
  auto& entries = impl_->entries;
  auto size_check = [&](std::int64_t w, std::int64_t h, const std::string& where) {
    check_frame_size(w, h, max_pixels, where.front() == '\'' ? where : fmt::format("'{}' {}", input, where));
    if (info_.nx == 0) {
      info_.nx = w;
      info_.ny = h;
    } else if (w != info_.nx || h != info_.ny) {
      throw InputError(fmt::format("frames of different sizes in '{}': {} is {}x{}, the first frame is {}x{}", input,
                                   where, w, h, info_.nx, info_.ny));
    }
  };
  if (fs::is_directory(input, ec)) {
    info_.kind = "folder";
    for (const fs::path& p : numbered_images(input)) {
      Entry e{has_ext(p, {".png"}) ? Container::png : Container::tiff, p.string(), "", 0};
      if (e.kind == Container::tiff && tiff_count_pages(e.file) > 1)
        throw InputError(fmt::format(
            "'{}' in folder '{}' is a multi-page TIFF (3-D data where a 2-D image is expected)", e.file, input));
      int w = 0, h = 0;
      image_size(e, &w, &h);
      size_check(w, h, fmt::format("'{}'", e.file));
      entries.push_back(e);
    }
    if (entries.empty()) throw InputError(fmt::format("folder '{}' holds no .tif/.tiff/.png images", input));
  } else if (split_hdf5(input, &h5file, &h5set)) {
    info_.kind = "HDF5";
    H5Dataset d(h5file, h5set);
    const bool stack = d.dims.size() == 3;
    const std::string where = fmt::format("'{}:{}'", h5file, h5set);
    check_frame_size(std::int64_t(std::min<hsize_t>(d.dims[stack ? 2 : 1], hsize_t(1) << 40)),
                     std::int64_t(std::min<hsize_t>(d.dims[stack ? 1 : 0], hsize_t(1) << 40)), max_pixels, where);
    if (stack && d.dims[0] > hsize_t(std::numeric_limits<int>::max()))
      throw InputError(fmt::format("{}: {} frames is too many", where, d.dims[0]));
    info_.ny = int(d.dims[stack ? 1 : 0]);
    info_.nx = int(d.dims[stack ? 2 : 1]);
    const int n = stack ? int(d.dims[0]) : 1;
    if (n == 0) throw InputError(fmt::format("'{}': dataset holds no frame", input));
    entries.push_back({Container::hdf5, h5file, h5set, stack ? 0 : -1});
    impl_->hdf5_stack = stack;
    info_.n_frames = n;
  } else if (fs::is_regular_file(input, ec)) {
    const fs::path p(input);
    if (has_ext(p, {".png"})) {
      info_.kind = "PNG";
      Entry e{Container::png, input, "", 0};
      png_read(input, &info_.nx, &info_.ny, nullptr);
      check_frame_size(info_.nx, info_.ny, max_pixels, fmt::format("'{}'", input));
      entries.push_back(e);
    } else if (has_ext(p, {".tif", ".tiff"})) {
      info_.kind = "TIFF";
      const int n = tiff_count_pages(input);
      impl_->tiff_pages = n;
      TiffHandle t(input);
      const TiffAxes axes = tiff_axes(t.tif);
      check_tiff_axes(axes, input, n);
      info_.axes = axes.kind;
      for (int k = 0; k < n; ++k) {
        if (!TIFFSetDirectory(t.tif, tdir_t(k)))
          throw InputError(fmt::format("'{}' page {}: cannot select page", input, k));
        const TiffPage pg = tiff_page_info(t.tif, fmt::format("'{}' page {}", input, k));
        size_check(pg.w, pg.h, fmt::format("page {}", k));
        entries.push_back({Container::tiff, input, "", k});
      }
    } else if (has_ext(p, {".npy"})) {
      info_.kind = "NumPy";
      impl_->npy = npy::read_header(input);
      const auto& sh = impl_->npy.shape;
      const bool stack = sh.size() == 3;
      check_frame_size(sh[stack ? 2 : 1], sh[stack ? 1 : 0], max_pixels, fmt::format("'{}'", input));
      if (stack && sh[0] > std::numeric_limits<int>::max())
        throw InputError(fmt::format("'{}': {} frames is too many", input, sh[0]));
      info_.ny = int(sh[stack ? 1 : 0]);
      info_.nx = int(sh[stack ? 2 : 1]);
      const int n = stack ? int(sh[0]) : 1;
      if (n == 0) throw InputError(fmt::format("'{}': array holds no frame", input));
      for (int k = 0; k < n; ++k) entries.push_back({Container::npy, input, "", k});
    } else if (has_ext(p, {".h5", ".hdf5", ".he5"})) {
      {
        H5Quiet quiet;
        const hid_t f = H5Fopen(input.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
        if (f < 0) throw InputError(fmt::format("'{}': cannot open HDF5 file (truncated, damaged or not HDF5)", input));
        H5Fclose(f);
      }
      throw InputError(
          fmt::format("'{}' is an HDF5 file but not a cellfield trajectory; name the label dataset as "
                      "'{}:/path/to/dataset'",
                      input, input));
    } else {
      throw InputError(
          fmt::format("'{}': unknown image type (expected .tif, .tiff, .png, .npy, file.h5:/dataset or a "
                      "folder)",
                      input));
    }
  } else {
    throw InputError(fmt::format("input '{}' does not exist", input));
  }
  if (!impl_->hdf5_stack) info_.n_frames = int(entries.size());
}

LabelStack::~LabelStack() = default;

template <class P>
void LabelStack::read_pixels(int k, int* nx, int* ny, std::vector<P>* out) const {
  if (k < 0 || k >= info_.n_frames)
    throw InputError(fmt::format("frame {} out of range (0..{})", k, info_.n_frames - 1));
  Entry e = impl_->entries[impl_->hdf5_stack ? 0 : std::size_t(k)];
  if (impl_->hdf5_stack) e.index = k;
  switch (e.kind) {
    case Container::tiff:
      if (!impl_->tiff || impl_->tiff_file != e.file) {
        impl_->tiff.reset();
        impl_->tiff = std::make_unique<TiffHandle>(e.file);
        impl_->tiff_file = e.file;
      }
      tiff_read_page(*impl_->tiff, e.file, e.index, info_.kind == "TIFF" ? impl_->tiff_pages : 1, nx, ny, out);
      break;
    case Container::png:
      if constexpr (std::is_same_v<P, std::uint32_t>) {
        png_read(e.file, nx, ny, out);
      } else {
        std::vector<std::uint32_t> px;
        png_read(e.file, nx, ny, &px);
        out->assign(px.begin(), px.end());
      }
      break;
    case Container::hdf5:
      hdf5_read_slice(e, nx, ny, out);
      break;
    case Container::npy:
      if constexpr (std::is_same_v<P, std::uint32_t>) {
        LabelImage img = npy::read_frame(e.file, impl_->npy, e.index);
        *nx = img.nx, *ny = img.ny, *out = std::move(img.labels);
      } else {
        GreyImage img = npy::read_frame_values(e.file, impl_->npy, e.index);
        *nx = img.nx, *ny = img.ny, *out = std::move(img.values);
      }
      break;
  }
  if (*nx != info_.nx || *ny != info_.ny)
    throw InputError(fmt::format("frame {} of '{}' changed size while reading", k, e.file));
}

LabelImage LabelStack::read(int k) const {
  LabelImage img;
  read_pixels(k, &img.nx, &img.ny, &img.labels);
  return img;
}

GreyImage LabelStack::read_values(int k) const {
  GreyImage img;
  read_pixels(k, &img.nx, &img.ny, &img.values);
  return img;
}

std::vector<LabelImage> read_label_stack(const std::string& input) {
  LabelStack s(input);
  std::vector<LabelImage> out;
  for (int k = 0; k < s.info().n_frames; ++k) out.push_back(s.read(k));
  return out;
}

LabelImage read_label_image(const std::string& input) {
  LabelStack s(input);
  if (s.info().n_frames != 1)
    throw InputError(
        fmt::format("'{}' holds {} frames (3-D data) where a single 2-D image is expected", input, s.info().n_frames));
  return s.read(0);
}

// --------------------------------------------------------------- writers ----

namespace {

// Pages may differ in size (sizes[k] = {nx, ny}); readers refuse such stacks.
void write_tiff_pages(const std::string& path, const std::vector<std::pair<int, int>>& sizes,
                      const std::vector<std::vector<double>>& frames, TiffSample sample) {
  TIFFSetErrorHandler(tiff_error_handler);
  TIFF* tif = TIFFOpen(path.c_str(), "w");
  if (!tif) throw Error(fmt::format("cannot write TIFF '{}'", path), ExitCode::runtime);
  const int bits = sample == TiffSample::u8 ? 8 : sample == TiffSample::u16 ? 16 : sample == TiffSample::f64 ? 64 : 32;
  const int format = (sample == TiffSample::f32 || sample == TiffSample::f64) ? SAMPLEFORMAT_IEEEFP : SAMPLEFORMAT_UINT;
  for (std::size_t k = 0; k < frames.size(); ++k) {
    const int nx = sizes[k].first, ny = sizes[k].second;
    if (frames[k].size() != std::size_t(nx) * std::size_t(ny)) {
      TIFFClose(tif);
      throw Error(fmt::format("write TIFF '{}': page {} has {} values for {}x{}", path, k, frames[k].size(), nx, ny),
                  ExitCode::internal);
    }
    std::vector<unsigned char> row(std::size_t(nx) * std::size_t(bits / 8));
    TIFFSetField(tif, TIFFTAG_IMAGEWIDTH, std::uint32_t(nx));
    TIFFSetField(tif, TIFFTAG_IMAGELENGTH, std::uint32_t(ny));
    TIFFSetField(tif, TIFFTAG_BITSPERSAMPLE, bits);
    TIFFSetField(tif, TIFFTAG_SAMPLEFORMAT, format);
    TIFFSetField(tif, TIFFTAG_SAMPLESPERPIXEL, 1);
    TIFFSetField(tif, TIFFTAG_PHOTOMETRIC, PHOTOMETRIC_MINISBLACK);
    TIFFSetField(tif, TIFFTAG_PLANARCONFIG, PLANARCONFIG_CONTIG);
    TIFFSetField(tif, TIFFTAG_ROWSPERSTRIP, std::uint32_t(ny));
    if (frames.size() > 1) {
      TIFFSetField(tif, TIFFTAG_SUBFILETYPE, FILETYPE_PAGE);
      TIFFSetField(tif, TIFFTAG_PAGENUMBER, std::uint16_t(k), std::uint16_t(frames.size()));
    }
    for (int y = 0; y < ny; ++y) {
      for (int x = 0; x < nx; ++x) {
        const double v = frames[k][std::size_t(y) * nx + x];
        unsigned char* p = row.data() + std::size_t(x) * (bits / 8);
        switch (sample) {
          case TiffSample::u8: {
            std::uint8_t t = std::uint8_t(v);
            std::memcpy(p, &t, 1);
            break;
          }
          case TiffSample::u16: {
            std::uint16_t t = std::uint16_t(v);
            std::memcpy(p, &t, 2);
            break;
          }
          case TiffSample::u32: {
            std::uint32_t t = std::uint32_t(v);
            std::memcpy(p, &t, 4);
            break;
          }
          case TiffSample::f32: {
            float t = float(v);
            std::memcpy(p, &t, 4);
            break;
          }
          case TiffSample::f64:
            std::memcpy(p, &v, 8);
            break;
        }
      }
      if (TIFFWriteScanline(tif, row.data(), std::uint32_t(y), 0) < 0) {
        TIFFClose(tif);
        throw Error(fmt::format("writing TIFF '{}' failed", path), ExitCode::runtime);
      }
    }
    TIFFWriteDirectory(tif);
  }
  TIFFClose(tif);
}

}  // namespace

void write_tiff_stack(const std::string& path, int nx, int ny, const std::vector<std::vector<double>>& frames,
                      TiffSample sample) {
  write_tiff_pages(path, std::vector<std::pair<int, int>>(frames.size(), {nx, ny}), frames, sample);
}

void write_label_tiff(const std::string& path, const std::vector<LabelImage>& frames) {
  if (frames.empty()) throw Error("write_label_tiff: no frames", ExitCode::internal);
  std::vector<std::vector<double>> data;
  std::vector<std::pair<int, int>> sizes;
  for (const auto& f : frames) {
    data.emplace_back(f.labels.begin(), f.labels.end());
    sizes.emplace_back(f.nx, f.ny);
  }
  write_tiff_pages(path, sizes, data, TiffSample::u32);
}

void write_label_png(const std::string& path, const LabelImage& image, int bit_depth) {
  FILE* fp = std::fopen(path.c_str(), "wb");
  if (!fp) throw Error(fmt::format("cannot write PNG '{}'", path), ExitCode::runtime);
  PngError err;
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, &err, png_error_fn, png_warning_fn);
  png_infop info = png_create_info_struct(png);
  const std::size_t bpp = bit_depth == 16 ? 2 : 1;
  unsigned char* row = static_cast<unsigned char*>(std::malloc(bpp * std::size_t(image.nx)));
  bool failed = false;
  if (setjmp(err.jmp)) {
    failed = true;
  } else {
    png_init_io(png, fp);
    png_set_IHDR(png, info, png_uint_32(image.nx), png_uint_32(image.ny), bit_depth, PNG_COLOR_TYPE_GRAY,
                 PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    png_write_info(png, info);
    for (int y = 0; y < image.ny; ++y) {
      for (int x = 0; x < image.nx; ++x) {
        const std::uint32_t v = image.at(x, y);
        if (bpp == 2) {
          row[2 * x] = (v >> 8) & 0xff;
          row[2 * x + 1] = v & 0xff;
        } else {
          row[x] = v & 0xff;
        }
      }
      png_write_row(png, row);
    }
    png_write_end(png, nullptr);
  }
  png_destroy_write_struct(&png, &info);
  std::free(row);
  std::fclose(fp);
  if (failed) throw Error(fmt::format("writing PNG '{}' failed: {}", path, err.msg), ExitCode::runtime);
}

}  // namespace cellfield::io
