#include "cellfield/io/table.hpp"

#include <fmt/format.h>
#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <system_error>

#include "cellfield/io/error.hpp"
#include "hdf5_util.hpp"

namespace cellfield::io {

Table::Table(std::vector<std::string> columns) : columns_(std::move(columns)) {}

std::size_t Table::column(const std::string& name) const {
  for (std::size_t i = 0; i < columns_.size(); ++i)
    if (columns_[i] == name) return i;
  throw Error(fmt::format("table has no column '{}'", name), ExitCode::internal);
}

void Table::add_row(std::vector<TableValue> values) {
  if (values.size() != columns_.size())
    throw Error(fmt::format("table row has {} values for {} columns", values.size(), columns_.size()),
                ExitCode::internal);
  rows_.push_back(std::move(values));
}

double Table::number(std::size_t row, const std::string& col) const {
  const TableValue& v = rows_.at(row).at(column(col));
  if (const auto* i = std::get_if<std::int64_t>(&v)) return double(*i);
  if (const auto* d = std::get_if<double>(&v)) return *d;
  throw Error(fmt::format("column '{}' is not numeric", col), ExitCode::internal);
}

namespace {

std::string csv_field(const TableValue& v) {
  if (const auto* i = std::get_if<std::int64_t>(&v)) return fmt::format("{}", *i);
  if (const auto* d = std::get_if<double>(&v)) {
    if (std::isnan(*d)) return "nan";
    if (std::isinf(*d)) return *d > 0 ? "inf" : "-inf";
    return fmt::format("{}", *d);  // shortest round-trip representation
  }
  const std::string& s = std::get<std::string>(v);
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) {
    if (c == '"') q += '"';
    q += c;
  }
  return q + "\"";
}

}  // namespace

std::string to_csv(const Table& table) {
  std::string out;
  for (std::size_t c = 0; c < table.columns().size(); ++c) {
    if (c) out += ',';
    out += csv_field(table.columns()[c]);
  }
  out += '\n';
  for (std::size_t r = 0; r < table.n_rows(); ++r) {
    const auto& row = table.row(r);
    for (std::size_t c = 0; c < row.size(); ++c) {
      if (c) out += ',';
      out += csv_field(row[c]);
    }
    out += '\n';
  }
  return out;
}

void write_csv(const Table& table, const std::string& path) { write_file_atomic(path, to_csv(table)); }

void write_json(const nlohmann::json& doc, const std::string& path, int indent) {
  // nlohmann already serialises non-finite numbers as null.
  write_file_atomic(path, doc.dump(indent) + "\n");
}

namespace {

thread_local OutputBatch* t_batch = nullptr;

std::string temporary_name(const std::string& path) {
  // Same folder as the target so that rename() is atomic (same file system).
  return fmt::format("{}.tmp.{}", path, static_cast<long>(::getpid()));
}

void rename_into_place(const std::string& tmp, const std::string& path) {
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const int err = errno;
    std::remove(tmp.c_str());
    throw Error(fmt::format("{}: cannot move the finished file into place: {}", path, std::strerror(err)),
                ExitCode::runtime);
  }
}

}  // namespace

void write_file_atomic(const std::string& path, const std::string& contents) {
  const std::string tmp = temporary_name(path);
  auto fail = [&](const char* what, int err, int fd) {
    if (fd >= 0) ::close(fd);
    std::remove(tmp.c_str());
    throw Error(fmt::format("{}: {}: {}", path, what, std::strerror(err)), ExitCode::runtime);
  };
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) fail("cannot create file", errno, -1);
  for (std::size_t done = 0; done < contents.size();) {
    const ssize_t n = ::write(fd, contents.data() + done, contents.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) fail("cannot write", n < 0 ? errno : EIO, fd);
    done += std::size_t(n);
  }
  // Network file systems may report a full disk only here.
  if (::close(fd) != 0) fail("cannot write", errno, -1);
  if (t_batch)
    t_batch->staged_.emplace_back(tmp, path);
  else
    rename_into_place(tmp, path);
}

void write_hdf5_arrays(const Hdf5Arrays& doc, const std::string& path) {
  for (const auto& a : doc.arrays) {
    std::size_t n = 1;
    for (auto d : a.shape) n *= d;
    if (n != a.values.size())
      throw Error(fmt::format("internal: {}: array '{}' has {} values for its shape", path, a.name, a.values.size()),
                  ExitCode::internal);
  }
  const std::string tmp = temporary_name(path);
  try {
    h5::QuietErrors quiet;
    h5::Handle f(H5Fcreate(tmp.c_str(), H5F_ACC_TRUNC, h5::untimed_file_plist(), H5P_DEFAULT));
    if (!f.valid()) h5::write_failed(path, "cannot create file");
    for (const auto& a : doc.arrays) {
      const std::vector<hsize_t> shape(a.shape.begin(), a.shape.end());
      h5::write_dataset(f, a.name, H5T_NATIVE_DOUBLE, H5T_IEEE_F64LE, shape, a.values.data());
    }
    for (const auto& [k, v] : doc.real_attributes) h5::write_attr(f, k, v);
    for (const auto& [k, v] : doc.integer_attributes) h5::write_attr(f, k, v);
    h5::check_write(H5Fflush(f, H5F_SCOPE_GLOBAL), f, "cannot write");
    f.reset();
  } catch (const Error& e) {
    std::remove(tmp.c_str());
    // The messages name the temporary file; the user knows the final one.
    std::string msg = e.what();
    for (auto at = msg.find(tmp); at != std::string::npos; at = msg.find(tmp)) msg.replace(at, tmp.size(), path);
    throw Error(msg, e.code());
  }
  if (t_batch)
    t_batch->staged_.emplace_back(tmp, path);
  else
    rename_into_place(tmp, path);
}

OutputBatch::OutputBatch() : outer_(t_batch) { t_batch = this; }

OutputBatch::~OutputBatch() {
  t_batch = outer_;
  if (!committed_)
    for (const auto& [tmp, path] : staged_) std::remove(tmp.c_str());
}

std::string OutputBatch::stage(const std::string& path) {
  staged_.emplace_back(temporary_name(path), path);
  return staged_.back().first;
}

void OutputBatch::commit() {
  t_batch = outer_;
  committed_ = true;
  for (std::size_t i = 0; i < staged_.size(); ++i) {
    try {
      rename_into_place(staged_[i].first, staged_[i].second);
    } catch (...) {
      for (std::size_t j = i + 1; j < staged_.size(); ++j) std::remove(staged_[j].first.c_str());
      throw;
    }
  }
}

}  // namespace cellfield::io
