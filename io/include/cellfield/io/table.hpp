#pragma once
// Generic tables with stable column names, written as CSV, and JSON documents.
// Every writer goes through write_file_atomic: the content is written to a
// temporary file next to the target and renamed over it, so a reader (or a
// crashed run) never sees a half-written file under the final name.
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <variant>
#include <vector>

namespace cellfield::io {

// One cell of a table: integers print exactly, doubles round-trip (shortest
// representation), NaN prints as "nan", strings are quoted when needed.
using TableValue = std::variant<std::int64_t, double, std::string>;

class Table {
 public:
  Table() = default;
  explicit Table(std::vector<std::string> columns);

  const std::vector<std::string>& columns() const { return columns_; }
  std::size_t n_rows() const { return rows_.size(); }
  const std::vector<TableValue>& row(std::size_t i) const { return rows_[i]; }
  // Index of a column by name; throws cellfield::Error when absent.
  std::size_t column(const std::string& name) const;

  // Throws cellfield::Error when the row length differs from the column count.
  void add_row(std::vector<TableValue> values);

  // Convenience accessors for tests and downstream code.
  double number(std::size_t row, const std::string& col) const;

 private:
  std::vector<std::string> columns_;
  std::vector<std::vector<TableValue>> rows_;
};

std::string to_csv(const Table& table);
void write_csv(const Table& table, const std::string& path);

// NaN and infinities are written as null (JSON has no NaN).
void write_json(const nlohmann::json& doc, const std::string& path, int indent = 2);

// A small HDF5 file of named arrays of reals and scalar attributes on its root
// group (e.g. `analyze flow`'s strain.h5), readable by h5py. Shapes are
// row-major (C order), the last index fastest.
struct Hdf5Array {
  std::string name;
  std::vector<std::size_t> shape;
  std::vector<double> values;  // product of shape
};
struct Hdf5Arrays {
  std::vector<Hdf5Array> arrays;
  std::vector<std::pair<std::string, double>> real_attributes;
  std::vector<std::pair<std::string, long>> integer_attributes;  // 64-bit
};
// Written like write_file_atomic (temporary name, rename; staged while an
// OutputBatch is open); a failed write throws cellfield::Error (exit 4) naming
// `path` and the system's reason. A shape that does not match the values is
// an internal error.
void write_hdf5_arrays(const Hdf5Arrays& doc, const std::string& path);

// Writes `contents` to `path` via a temporary file and rename; a failed write
// (disk full, ...) throws cellfield::Error with exit code 4 naming the path and
// the system's reason, and leaves no temporary file. While an OutputBatch is
// open on this thread, the rename waits for the batch's commit().
void write_file_atomic(const std::string& path, const std::string& contents);

// All of a command's output files or none (docs/errors.md): while a batch is
// open, write_file_atomic (and so write_csv, write_json, the VTK writers)
// leaves each file under its temporary name; commit() renames them all into
// place once every one was written. A batch destroyed without commit() (an
// exception on the way) removes its temporaries, so a failing analysis leaves
// no table, complete or not, and no temporary file.
class OutputBatch {
 public:
  OutputBatch();
  ~OutputBatch();
  OutputBatch(const OutputBatch&) = delete;
  OutputBatch& operator=(const OutputBatch&) = delete;

  // A temporary name for `path` (next to it), for a file written by other
  // means (HDF5); renamed to `path` by commit().
  std::string stage(const std::string& path);
  void commit();

 private:
  friend void write_file_atomic(const std::string&, const std::string&);
  friend void write_hdf5_arrays(const Hdf5Arrays&, const std::string&);
  std::vector<std::pair<std::string, std::string>> staged_;  // temporary, final
  OutputBatch* outer_ = nullptr;
  bool committed_ = false;
};

}  // namespace cellfield::io
