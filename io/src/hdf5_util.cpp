#include "hdf5_util.hpp"

#include <fmt/format.h>

#include <cstring>
#include <numeric>

#include "cellfield/io/error.hpp"

namespace cellfield::io::h5 {

Handle untimed_group_plist() {
  Handle p(H5Pcreate(H5P_GROUP_CREATE));
  H5Pset_obj_track_times(p, false);
  return p;
}

Handle untimed_file_plist() {
  Handle p(H5Pcreate(H5P_FILE_CREATE));
  H5Pset_obj_track_times(p, false);
  return p;
}

Handle untimed_dataset_plist() {
  Handle p(H5Pcreate(H5P_DATASET_CREATE));
  H5Pset_obj_track_times(p, false);
  return p;
}

void Handle::reset() {
  if (id_ < 0) return;
  // A close that fails (its final flush hit a full disk) is not reported
  // again: the write that failed first was.
  QuietErrors quiet;
  switch (H5Iget_type(id_)) {
    case H5I_FILE:
      H5Fclose(id_);
      break;
    case H5I_GROUP:
      H5Gclose(id_);
      break;
    case H5I_DATASET:
      H5Dclose(id_);
      break;
    case H5I_DATASPACE:
      H5Sclose(id_);
      break;
    case H5I_DATATYPE:
      H5Tclose(id_);
      break;
    case H5I_ATTR:
      H5Aclose(id_);
      break;
    case H5I_GENPROP_LST:
      H5Pclose(id_);
      break;
    default:
      break;
  }
  id_ = H5I_INVALID_HID;
}

QuietErrors::QuietErrors() {
  H5Eget_auto2(H5E_DEFAULT, &func_, &data_);
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
}
QuietErrors::~QuietErrors() { H5Eset_auto2(H5E_DEFAULT, func_, data_); }

hid_t check(hid_t id, const std::string& what) {
  if (id < 0) throw InputError(what);
  return id;
}
void check_status(herr_t st, const std::string& what) {
  if (st < 0) throw InputError(what);
}

namespace {
struct StackText {
  std::string os, innermost;
};
herr_t scan_error(unsigned n, const H5E_error2_t* e, void* data) {
  auto& t = *static_cast<StackText*>(data);
  const std::string desc = e && e->desc ? e->desc : "";
  if (n == 0) t.innermost = desc;
  const std::string key = "error message = '";
  if (const auto p = desc.find(key); p != std::string::npos && t.os.empty()) {
    const auto q = desc.find('\'', p + key.size());
    t.os = desc.substr(p + key.size(), q == std::string::npos ? std::string::npos : q - p - key.size());
  }
  return 0;
}
}  // namespace

std::string os_error() {
  StackText t;
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, scan_error, &t);
  if (!t.os.empty()) return t.os;
  return t.innermost.empty() ? "unknown reason (HDF5 gave none)" : t.innermost;
}

namespace {
// A name from one of HDF5's two-call getters (H5Fget_name, H5Iget_name).
std::string h5_name(ssize_t (*get)(hid_t, char*, size_t), hid_t obj, const char* unknown) {
  const ssize_t n = get(obj, nullptr, 0);
  if (n <= 0) return unknown;
  std::string s(std::size_t(n) + 1, '\0');
  get(obj, s.data(), s.size());
  s.resize(std::size_t(n));
  return s;
}
}  // namespace

std::string file_name(hid_t obj) { return h5_name(H5Fget_name, obj, "HDF5 file"); }

void write_failed(const std::string& file, const std::string& what) {
  throw RuntimeFailure(fmt::format("{}: {}: {}", file, what, os_error()));
}

namespace {
// The reason first: any further HDF5 call (H5Fget_name) clears the error stack.
[[noreturn]] void write_failed_at(hid_t obj, const std::string& what) {
  const std::string reason = os_error();
  throw RuntimeFailure(fmt::format("{}: {}: {}", file_name(obj), what, reason));
}
}  // namespace

void check_write(herr_t st, hid_t obj, const std::string& what) {
  if (st < 0) write_failed_at(obj, what);
}

hid_t check_write(hid_t id, hid_t obj, const std::string& what) {
  if (id < 0) write_failed_at(obj, what);
  return id;
}

bool has_attr(hid_t obj, const std::string& name) { return H5Aexists(obj, name.c_str()) > 0; }

namespace {
// Opens attribute `name` and checks that it holds exactly one value: the
// readers below read one value into a buffer of one, so an array-valued
// attribute from a foreign or damaged file must not reach H5Aread.
Handle open_scalar_attr(hid_t obj, const std::string& name, const std::string& file) {
  if (!has_attr(obj, name)) throw InputError(fmt::format("{}: missing attribute '{}'", file, name));
  Handle attr(check(H5Aopen(obj, name.c_str(), H5P_DEFAULT), file + ": cannot open attribute " + name));
  Handle space(H5Aget_space(attr));
  if (!space.valid() || H5Sget_simple_extent_npoints(space) != 1)
    throw InputError(fmt::format("{}: attribute '{}' does not hold a single value", file, name));
  return attr;
}
}  // namespace

namespace {
void replace_attr(hid_t obj, const std::string& name) {
  if (has_attr(obj, name)) H5Adelete(obj, name.c_str());
}
}  // namespace

void write_attr(hid_t obj, const std::string& name, const std::string& value) {
  replace_attr(obj, name);
  Handle type(H5Tcopy(H5T_C_S1));
  H5Tset_size(type, value.size() + 1);
  H5Tset_strpad(type, H5T_STR_NULLTERM);
  H5Tset_cset(type, H5T_CSET_UTF8);
  Handle space(H5Screate(H5S_SCALAR));
  Handle attr(check_write(H5Acreate2(obj, name.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT), obj,
                          "cannot create attribute " + name));
  check_write(H5Awrite(attr, type, value.c_str()), obj, "cannot write attribute " + name);
}

void write_attr(hid_t obj, const std::string& name, double value) {
  replace_attr(obj, name);
  Handle space(H5Screate(H5S_SCALAR));
  Handle attr(check_write(H5Acreate2(obj, name.c_str(), H5T_IEEE_F64LE, space, H5P_DEFAULT, H5P_DEFAULT), obj,
                          "cannot create attribute " + name));
  check_write(H5Awrite(attr, H5T_NATIVE_DOUBLE, &value), obj, "cannot write attribute " + name);
}

void write_attr(hid_t obj, const std::string& name, long value) {
  replace_attr(obj, name);
  Handle space(H5Screate(H5S_SCALAR));
  const long long v = value;
  Handle attr(check_write(H5Acreate2(obj, name.c_str(), H5T_STD_I64LE, space, H5P_DEFAULT, H5P_DEFAULT), obj,
                          "cannot create attribute " + name));
  check_write(H5Awrite(attr, H5T_NATIVE_LLONG, &v), obj, "cannot write attribute " + name);
}

std::string read_attr_string(hid_t obj, const std::string& name, const std::string& file) {
  Handle attr = open_scalar_attr(obj, name, file);
  Handle ftype(H5Aget_type(attr));
  if (H5Tget_class(ftype) != H5T_STRING)
    throw InputError(fmt::format("{}: attribute '{}' is not a string", file, name));
  if (H5Tis_variable_str(ftype) > 0) {
    Handle mtype(H5Tcopy(H5T_C_S1));
    H5Tset_size(mtype, H5T_VARIABLE);
    H5Tset_cset(mtype, H5Tget_cset(ftype));
    char* s = nullptr;
    check_status(H5Aread(attr, mtype, &s), file + ": cannot read attribute " + name);
    std::string out = s ? s : "";
    H5free_memory(s);
    return out;
  }
  const std::size_t n = H5Tget_size(ftype);
  std::string buf(n + 1, '\0');
  check_status(H5Aread(attr, ftype, buf.data()), file + ": cannot read attribute " + name);
  buf.resize(std::strlen(buf.c_str()));
  return buf;
}

double read_attr_double(hid_t obj, const std::string& name, const std::string& file) {
  Handle attr = open_scalar_attr(obj, name, file);
  double v = 0;
  check_status(H5Aread(attr, H5T_NATIVE_DOUBLE, &v), file + ": cannot read attribute " + name);
  return v;
}

long read_attr_long(hid_t obj, const std::string& name, const std::string& file) {
  Handle attr = open_scalar_attr(obj, name, file);
  long long v = 0;
  check_status(H5Aread(attr, H5T_NATIVE_LLONG, &v), file + ": cannot read attribute " + name);
  return long(v);
}

bool has_link(hid_t loc, const std::string& path) {
  // Check each component so that a missing intermediate group is not an error.
  std::size_t pos = 0;
  while (true) {
    pos = path.find('/', pos + 1);
    const std::string part = path.substr(0, pos);
    if (H5Lexists(loc, part.c_str(), H5P_DEFAULT) <= 0) return false;
    if (pos == std::string::npos) return true;
  }
}

namespace {
std::string object_name(hid_t obj) { return h5_name(H5Iget_name, obj, "?"); }
[[noreturn]] void dataset_write_failed(hid_t dset, const char* verb) {
  const std::string reason = os_error();  // before the stack is cleared
  throw RuntimeFailure(fmt::format("{}: {} dataset {}: {}", file_name(dset), verb, object_name(dset), reason));
}
}  // namespace

std::vector<hsize_t> dims(hid_t dset) {
  Handle space(H5Dget_space(dset));
  const int rank = H5Sget_simple_extent_ndims(space);
  std::vector<hsize_t> d(rank > 0 ? rank : 0);
  if (rank > 0) H5Sget_simple_extent_dims(space, d.data(), nullptr);
  return d;
}

bool compact_storage_too_small(hid_t dset) {
  Handle dcpl(H5Dget_create_plist(dset));
  if (!dcpl.valid() || H5Pget_layout(dcpl) != H5D_COMPACT) return false;
  Handle type(H5Dget_type(dset)), space(H5Dget_space(dset));
  const hssize_t n = H5Sget_simple_extent_npoints(space);
  const std::size_t size = type.valid() ? H5Tget_size(type) : 0;
  if (n < 0 || size == 0) return true;
  return H5Dget_storage_size(dset) / size < hsize_t(n);
}

Handle create_extendible(hid_t loc, const std::string& name, hid_t type, std::vector<hsize_t> item_dims,
                         std::vector<hsize_t> chunk_item_dims, int deflate_level) {
  std::vector<hsize_t> cur{0}, max{H5S_UNLIMITED}, chunk{1};
  for (auto d : item_dims) {
    cur.push_back(d);
    max.push_back(d);
  }
  for (auto d : chunk_item_dims) chunk.push_back(d);
  Handle space(H5Screate_simple(int(cur.size()), cur.data(), max.data()));
  Handle dcpl = untimed_dataset_plist();
  H5Pset_chunk(dcpl, int(chunk.size()), chunk.data());
  if (deflate_level > 0) {
    H5Pset_shuffle(dcpl);
    H5Pset_deflate(dcpl, unsigned(deflate_level));
  }
  return Handle(check_write(H5Dcreate2(loc, name.c_str(), type, space, H5P_DEFAULT, dcpl, H5P_DEFAULT), loc,
                            "cannot create dataset " + name));
}

namespace {
// Grows dimension 0 to `index + 1` and writes item `index`, or (part) only its
// entries [first, first + count) along dimension 1.
void write_item_slab(hid_t dset, hsize_t index, bool part, hsize_t first, hsize_t count, hid_t memtype,
                     const void* data) {
  auto d = dims(dset);
  if (part && (d.size() < 2 || first + count > d[1])) dataset_write_failed(dset, "cannot write (entries out of range)");
  if (d[0] < index + 1) {
    d[0] = index + 1;
    if (H5Dset_extent(dset, d.data()) < 0) dataset_write_failed(dset, "cannot extend");
  }
  Handle fspace(H5Dget_space(dset));
  std::vector<hsize_t> start(d.size(), 0), n = d;
  start[0] = index;
  n[0] = 1;
  if (part) {
    start[1] = first;
    n[1] = count;
  }
  H5Sselect_hyperslab(fspace, H5S_SELECT_SET, start.data(), nullptr, n.data(), nullptr);
  Handle mspace(H5Screate_simple(int(n.size()), n.data(), nullptr));
  if (H5Dwrite(dset, memtype, mspace, fspace, H5P_DEFAULT, data) < 0) dataset_write_failed(dset, "cannot write");
}
}  // namespace

void write_item(hid_t dset, hsize_t index, hid_t memtype, const void* data) {
  write_item_slab(dset, index, false, 0, 0, memtype, data);
}

void write_item_part(hid_t dset, hsize_t index, hsize_t first, hsize_t count, hid_t memtype, const void* data) {
  if (count > 0) write_item_slab(dset, index, true, first, count, memtype, data);
}

void read_item(hid_t dset, hsize_t index, hid_t memtype, void* data, const std::string& what) {
  auto d = dims(dset);
  if (d.empty() || index >= d[0]) throw InputError(what + ": frame out of range");
  Handle fspace(H5Dget_space(dset));
  std::vector<hsize_t> start(d.size(), 0), count = d;
  start[0] = index;
  count[0] = 1;
  H5Sselect_hyperslab(fspace, H5S_SELECT_SET, start.data(), nullptr, count.data(), nullptr);
  Handle mspace(H5Screate_simple(int(count.size()), count.data(), nullptr));
  if (compact_storage_too_small(dset))
    throw InputError(what + ": cannot read (damaged file: dataset shorter than its size)");
  check_status(H5Dread(dset, memtype, mspace, fspace, H5P_DEFAULT, data),
               what + ": cannot read (truncated or damaged file?)");
}

Handle create_ragged(hid_t loc, const std::string& name, hid_t type, hsize_t chunk, int deflate_level) {
  hsize_t cur = 0, max = H5S_UNLIMITED;
  Handle space(H5Screate_simple(1, &cur, &max));
  Handle dcpl = untimed_dataset_plist();
  H5Pset_chunk(dcpl, 1, &chunk);
  if (deflate_level > 0) {
    H5Pset_shuffle(dcpl);
    H5Pset_deflate(dcpl, unsigned(deflate_level));
  }
  return Handle(check_write(H5Dcreate2(loc, name.c_str(), type, space, H5P_DEFAULT, dcpl, H5P_DEFAULT), loc,
                            "cannot create dataset " + name));
}

void write_range(hid_t dset, hsize_t at, hsize_t count, hid_t memtype, const void* data) {
  if (count == 0) return;
  auto d = dims(dset);
  if (d.size() != 1) dataset_write_failed(dset, "cannot write (not one-dimensional)");
  if (d[0] < at + count) {
    d[0] = at + count;
    if (H5Dset_extent(dset, d.data()) < 0) dataset_write_failed(dset, "cannot extend");
  }
  Handle fspace(H5Dget_space(dset));
  H5Sselect_hyperslab(fspace, H5S_SELECT_SET, &at, nullptr, &count, nullptr);
  Handle mspace(H5Screate_simple(1, &count, nullptr));
  if (H5Dwrite(dset, memtype, mspace, fspace, H5P_DEFAULT, data) < 0) dataset_write_failed(dset, "cannot write");
}

void read_range(hid_t dset, hsize_t at, hsize_t count, hid_t memtype, void* data, const std::string& what) {
  if (count == 0) return;
  auto d = dims(dset);
  if (d.size() != 1 || at > d[0] || count > d[0] - at)
    throw InputError(what + ": values beyond the end of their dataset (truncated or damaged file?)");
  Handle fspace(H5Dget_space(dset));
  H5Sselect_hyperslab(fspace, H5S_SELECT_SET, &at, nullptr, &count, nullptr);
  Handle mspace(H5Screate_simple(1, &count, nullptr));
  if (compact_storage_too_small(dset))
    throw InputError(what + ": cannot read (damaged file: dataset shorter than its size)");
  check_status(H5Dread(dset, memtype, mspace, fspace, H5P_DEFAULT, data),
               what + ": cannot read (truncated or damaged file?)");
}

void write_dataset(hid_t loc, const std::string& name, hid_t memtype, hid_t filetype, const std::vector<hsize_t>& shape,
                   const void* data) {
  Handle space(H5Screate_simple(int(shape.size()), shape.data(), nullptr));
  Handle dset(
      check_write(H5Dcreate2(loc, name.c_str(), filetype, space, H5P_DEFAULT, untimed_dataset_plist(), H5P_DEFAULT),
                  loc, "cannot create dataset " + name));
  check_write(H5Dwrite(dset, memtype, H5S_ALL, H5S_ALL, H5P_DEFAULT, data), loc, "cannot write dataset " + name);
}

void write_part(hid_t dset, const std::string& name, hsize_t first, hsize_t count, hid_t memtype, const void* data) {
  if (count == 0) return;
  Handle fspace(H5Dget_space(dset));
  H5Sselect_hyperslab(fspace, H5S_SELECT_SET, &first, nullptr, &count, nullptr);
  Handle mspace(H5Screate_simple(1, &count, nullptr));
  check_write(H5Dwrite(dset, memtype, mspace, fspace, H5P_DEFAULT, data), dset, "cannot write dataset " + name);
}

void read_part(hid_t dset, const std::string& name, hsize_t first, hsize_t count, hid_t memtype, void* data,
               const std::string& file) {
  const auto d = dims(dset);
  const hsize_t n = d.empty() ? 1 : d[0];
  if (d.size() > 1 || first > n || count > n - first)
    throw InputError(
        fmt::format("{}: values [{}, {}) of dataset '{}' asked for, it has {}", file, first, first + count, name, n));
  if (count == 0) return;
  if (compact_storage_too_small(dset))
    throw InputError(fmt::format("{}: dataset '{}' is shorter than its size (damaged file?)", file, name));
  if (d.empty()) {  // a scalar dataset: its one value
    check_status(H5Dread(dset, memtype, H5S_ALL, H5S_ALL, H5P_DEFAULT, data), file + ": cannot read " + name);
    return;
  }
  Handle fspace(H5Dget_space(dset));
  H5Sselect_hyperslab(fspace, H5S_SELECT_SET, &first, nullptr, &count, nullptr);
  Handle mspace(H5Screate_simple(1, &count, nullptr));
  check_status(H5Dread(dset, memtype, mspace, fspace, H5P_DEFAULT, data), file + ": cannot read " + name);
}

void read_dataset(hid_t loc, const std::string& name, hid_t memtype, std::size_t n_expected, void* data,
                  const std::string& file) {
  if (!has_link(loc, name)) throw InputError(fmt::format("{}: missing dataset '{}'", file, name));
  Handle dset(check(H5Dopen2(loc, name.c_str(), H5P_DEFAULT), file + ": cannot open " + name));
  auto d = dims(dset);
  const std::size_t n = std::accumulate(d.begin(), d.end(), std::size_t(1), std::multiplies<>());
  if (n != n_expected)
    throw InputError(fmt::format("{}: dataset '{}' has {} values, expected {}", file, name, n, n_expected));
  if (compact_storage_too_small(dset))
    throw InputError(fmt::format("{}: dataset '{}' is shorter than its size (damaged file?)", file, name));
  check_status(H5Dread(dset, memtype, H5S_ALL, H5S_ALL, H5P_DEFAULT, data), file + ": cannot read " + name);
}

}  // namespace cellfield::io::h5
