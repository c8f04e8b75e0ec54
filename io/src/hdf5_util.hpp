#pragma once
// Small RAII layer over the HDF5 C API, private to cellfield::io.
#include <hdf5.h>

#include <string>
#include <vector>

namespace cellfield::io::h5 {

// Owns one HDF5 identifier and closes it with the matching H5*close.
class Handle {
 public:
  Handle() = default;
  explicit Handle(hid_t id) : id_(id) {}
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  Handle(Handle&& o) noexcept : id_(o.id_) { o.id_ = H5I_INVALID_HID; }
  Handle& operator=(Handle&& o) noexcept {
    if (this != &o) {
      reset();
      id_ = o.id_;
      o.id_ = H5I_INVALID_HID;
    }
    return *this;
  }
  ~Handle() { reset(); }
  hid_t get() const { return id_; }
  operator hid_t() const { return id_; }
  bool valid() const { return id_ >= 0; }
  void reset();

 private:
  hid_t id_ = H5I_INVALID_HID;
};

// Creation property lists for groups and datasets without HDF5's object
// timestamps (on by default, to the second, and checksummed), so that the same
// data written at another time gives the same bytes.
Handle untimed_group_plist();
Handle untimed_dataset_plist();
Handle untimed_file_plist();  // file creation: the root group

// Silences HDF5's own error stack printing for the lifetime of the object;
// cellfield reports its own messages.
class QuietErrors {
 public:
  QuietErrors();
  ~QuietErrors();

 private:
  H5E_auto2_t func_ = nullptr;
  void* data_ = nullptr;
};

// Throws cellfield::InputError(`what`) when id < 0.
hid_t check(hid_t id, const std::string& what);
void check_status(herr_t st, const std::string& what);

// Writers: a failed write (disk full, quota, I/O error) is a runtime failure
// (exit code 4) naming the file and the operating system's reason, which
// libhdf5 keeps on its error stack ("errno = 28, error message = 'No space
// left on device'"). os_error() returns that reason, or the innermost HDF5
// message when the stack holds no errno.
std::string os_error();
[[noreturn]] void write_failed(const std::string& file, const std::string& what);
void check_write(herr_t st, hid_t obj, const std::string& what);
hid_t check_write(hid_t id, hid_t obj, const std::string& what);
// Name of the file holding `obj` (for messages).
std::string file_name(hid_t obj);

bool has_attr(hid_t obj, const std::string& name);
void write_attr(hid_t obj, const std::string& name, const std::string& value);
void write_attr(hid_t obj, const std::string& name, double value);
void write_attr(hid_t obj, const std::string& name, long value);
std::string read_attr_string(hid_t obj, const std::string& name, const std::string& file);
double read_attr_double(hid_t obj, const std::string& name, const std::string& file);
long read_attr_long(hid_t obj, const std::string& name, const std::string& file);

bool has_link(hid_t loc, const std::string& path);
// Dimensions of a dataset.
std::vector<hsize_t> dims(hid_t dset);
// True when `dset` is stored compactly (inside its object header) in fewer
// bytes than its dataspace and type need. Only a damaged file does that, and
// libhdf5 1.10.8 then reads past its own buffer into the caller's data
// (found by fuzz_label_hdf5, docs/fuzzing.md), so every H5Dread of cellfield
// checks this first.
bool compact_storage_too_small(hid_t dset);

// Creates a chunked dataset extendible along its first dimension (initial size
// 0), with shuffle + deflate when level > 0.
Handle create_extendible(hid_t loc, const std::string& name, hid_t type, std::vector<hsize_t> item_dims,
                         std::vector<hsize_t> chunk_item_dims, int deflate_level);
// Grows dimension 0 to `index + 1` and writes `data` (one item) at `index`.
void write_item(hid_t dset, hsize_t index, hid_t memtype, const void* data);
// The same for entries [first, first + count) of dimension 1 of item `index`
// (`data` holds those entries).
void write_item_part(hid_t dset, hsize_t index, hsize_t first, hsize_t count, hid_t memtype, const void* data);
// Reads item `index` (along dim 0) into `data`, which must hold one item.
void read_item(hid_t dset, hsize_t index, hid_t memtype, void* data, const std::string& what);

// One-dimensional extendible dataset of values appended in runs of any length
// (the ragged arrays of compact level sets), chunks of `chunk` values, shuffle
// + deflate when level > 0.
Handle create_ragged(hid_t loc, const std::string& name, hid_t type, hsize_t chunk, int deflate_level);
// Grows the dataset to `at + count` values and writes `data` there.
void write_range(hid_t dset, hsize_t at, hsize_t count, hid_t memtype, const void* data);
// Reads `count` values from `at`; refused (InputError) when outside the dataset.
void read_range(hid_t dset, hsize_t at, hsize_t count, hid_t memtype, void* data, const std::string& what);

// Whole-dataset helpers (checkpoints).
void write_dataset(hid_t loc, const std::string& name, hid_t memtype, hid_t filetype, const std::vector<hsize_t>& shape,
                   const void* data);
// Values [first, first + count) of a one-dimensional dataset (checkpoints
// written and read in pieces); read_part refuses (InputError naming `file` and
// `name`) a range beyond the dataset.
void write_part(hid_t dset, const std::string& name, hsize_t first, hsize_t count, hid_t memtype, const void* data);
void read_part(hid_t dset, const std::string& name, hsize_t first, hsize_t count, hid_t memtype, void* data,
               const std::string& file);
void read_dataset(hid_t loc, const std::string& name, hid_t memtype, std::size_t n_expected, void* data,
                  const std::string& file);

}  // namespace cellfield::io::h5
