#include "cellfield/io/table.hpp"

#include <fmt/format.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <system_error>

#include "cellfield/io/error.hpp"

namespace cellfield::io {

Table::Table(std::vector<std::string> columns) : columns_(std::move(columns)) {}

std::size_t Table::column(const std::string& name) const {
  for (std::size_t i = 0; i < columns_.size(); ++i)
    if (columns_[i] == name) return i;
  throw Error(fmt::format("table has no column '{}'", name), ExitCode::internal);
}

void Table::add_row(std::vector<TableValue> values) {
  if (values.size() != columns_.size())
    throw Error(
        fmt::format("table row has {} values for {} columns", values.size(), columns_.size()),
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

void write_csv(const Table& table, const std::string& path) {
  write_file_atomic(path, to_csv(table));
}

void write_json(const nlohmann::json& doc, const std::string& path, int indent) {
  // nlohmann already serialises non-finite numbers as null.
  write_file_atomic(path, doc.dump(indent) + "\n");
}

void write_file_atomic(const std::string& path, const std::string& contents) {
  namespace fs = std::filesystem;
  const fs::path target(path);
  // Same directory as the target so that rename() is atomic (same file system).
  fs::path tmp = target;
  tmp += fmt::format(".tmp.{}", static_cast<long>(::getpid()));
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw Error(fmt::format("cannot write '{}'", path), ExitCode::runtime);
    out.write(contents.data(), std::streamsize(contents.size()));
    out.flush();
    if (!out) {
      std::error_code ec;
      fs::remove(tmp, ec);
      throw Error(fmt::format("writing '{}' failed (disk full?)", path), ExitCode::runtime);
    }
  }
  std::error_code ec;
  fs::rename(tmp, target, ec);
  if (ec) {
    fs::remove(tmp, ec);
    throw Error(fmt::format("cannot move finished file into place at '{}'", path),
                ExitCode::runtime);
  }
}

}  // namespace cellfield::io
