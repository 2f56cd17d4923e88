// SPDX-License-Identifier: MIT
#include "hapticon/core/recording/recording_csv.hpp"

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <sstream>
#include <system_error>

#include "hapticon/core/util/input_file.hpp"

namespace hapticon::core {

namespace {

constexpr std::size_t kMaxField = 32;  // longest std::to_chars shortest double is 24 chars

std::string describe(std::string_view field) {
  constexpr std::size_t kShown = 40;
  std::string s(field.substr(0, kShown));
  if (field.size() > kShown) s += "...";
  return "'" + s + "'";
}

std::string_view trimCr(std::string_view line) {
  if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
  return line;
}

std::string joinNames(const std::vector<std::string>& names) {
  std::string s;
  for (const std::string& n : names)
    s += (s.empty() ? "" : ", ") + n;
  return s;
}

}  // namespace

std::vector<std::string> jointColumnNames(std::string_view prefix, int count) {
  std::vector<std::string> names;
  names.reserve(static_cast<std::size_t>(count));
  for (int i = 1; i <= count; ++i)
    names.push_back(std::string(prefix) + std::to_string(i));
  return names;
}

std::vector<std::string> simulationCsvColumns() {
  std::vector<std::string> c{"t"};
  for (const auto& [prefix, n] : {std::pair<const char*, int>{"qm", 7},
                                  {"tau", 7},
                                  {"q", 7},
                                  {"qd", 7},
                                  {"qdd", 7},
                                  {"text", 6}}) {
    for (std::string& name : jointColumnNames(prefix, n))
      c.push_back(std::move(name));
  }
  return c;
}

std::vector<std::string> recordingInputColumns() {
  std::vector<std::string> c{"t"};
  for (std::string& name : jointColumnNames("qm", 7))
    c.push_back(std::move(name));
  for (std::string& name : jointColumnNames("tau", 7))
    c.push_back(std::move(name));
  return c;
}

RecordingCsvError::RecordingCsvError(std::string file, std::size_t line, std::size_t column,
                                     std::string message)
    : std::runtime_error([&] {
        std::string s = file + ": ";
        if (line > 0) s += "line " + std::to_string(line) + (column > 0 ? ", " : ": ");
        // A message starting with "(name)" names the column: "column 5 (qm4): ...".
        if (column > 0) {
          s += "column " + std::to_string(column) + (message.rfind('(', 0) == 0 ? " " : ": ");
        }
        return s + message;
      }()),
      file_(std::move(file)),
      line_(line),
      column_(column) {}

// ---------------------------------------------------------------------------------------------
// CsvWriter

CsvWriter::CsvWriter(const std::string& path, std::vector<std::string> columns,
                     std::size_t buffer_bytes)
    : path_(path), columns_(std::move(columns)) {
  if (columns_.empty()) throw RecordingCsvError(path_, 0, 0, "no columns (expected at least one)");
  for (std::size_t i = 0; i < columns_.size(); ++i) {
    const std::string& c = columns_[i];
    if (c.empty() || c.find_first_of(",\"\r\n") != std::string::npos) {
      throw RecordingCsvError(
          path_, 1, i + 1,
          "column name " + describe(c) + " is empty or holds a comma, quote or line break");
    }
  }
  file_ = std::fopen(path_.c_str(), "wb");
  if (file_ == nullptr) {
    throw RecordingCsvError(path_, 0, 0,
                            std::string("cannot open for writing: ") + std::strerror(errno));
  }
  buffer_.resize(std::max<std::size_t>(buffer_bytes, 64 * kMaxField));
  for (std::size_t i = 0; i < columns_.size(); ++i) {
    const std::string field = (i ? "," : "") + columns_[i];
    if (used_ + field.size() + 1 > buffer_.size()) writeOut();
    if (field.size() + 1 > buffer_.size()) buffer_.resize(field.size() + 1);
    std::memcpy(buffer_.data() + used_, field.data(), field.size());
    used_ += field.size();
  }
  buffer_[used_++] = '\n';
}

CsvWriter::~CsvWriter() {
  if (file_ != nullptr) {
    if (used_ > 0) std::fwrite(buffer_.data(), 1, used_, file_);
    std::fclose(file_);
  }
}

void CsvWriter::fail(const std::string& what) const {
  throw RecordingCsvError(path_, 0, 0, what + ": " + std::strerror(errno));
}

void CsvWriter::writeOut() {
  if (used_ == 0) return;
  if (file_ == nullptr) throw RecordingCsvError(path_, 0, 0, "write after close");
  if (std::fwrite(buffer_.data(), 1, used_, file_) != used_) fail("write failed");
  used_ = 0;
}

void CsvWriter::add(double v) {
  if (used_ + kMaxField + 1 > buffer_.size()) writeOut();
  char* p = buffer_.data() + used_;
  if (fields_ > 0) *p++ = ',';
  const auto res = std::to_chars(p, buffer_.data() + buffer_.size(), v);
  used_ = static_cast<std::size_t>(res.ptr - buffer_.data());
  ++fields_;
}

void CsvWriter::endRow() {
  if (fields_ != columns_.size()) {
    throw std::logic_error(path_ + ": row " + std::to_string(rows_ + 1) + " has " +
                           std::to_string(fields_) + " fields, expected " +
                           std::to_string(columns_.size()));
  }
  if (used_ + 1 > buffer_.size()) writeOut();
  buffer_[used_++] = '\n';
  fields_ = 0;
  ++rows_;
}

void CsvWriter::writeRow(const SimulationRow& row) {
  add(row.t);
  add(row.qm);
  add(row.tau);
  add(row.q);
  add(row.qd);
  add(row.qdd);
  add(row.text);
  endRow();
}

void CsvWriter::flush() {
  writeOut();
  if (file_ != nullptr && std::fflush(file_) != 0) fail("write failed");
}

void CsvWriter::close() {
  if (file_ == nullptr) return;
  writeOut();
  std::FILE* f = file_;
  file_ = nullptr;
  if (std::fclose(f) != 0) fail("close failed");
}

// ---------------------------------------------------------------------------------------------
// Recording

Recording Recording::read(const std::string& path, const std::vector<std::string>& required) {
  std::string text;
  try {
    text = readInputFile(path, kMaxRecordingFileBytes, "a recording (CSV)");
  } catch (const InputFileError& e) {
    throw RecordingCsvError(path, 0, 0, e.message());
  }
  return parse(text, path, required);
}

Recording Recording::parse(std::string_view text, const std::string& origin,
                           const std::vector<std::string>& required) {
  Recording r;
  r.origin_ = origin;
  // A UTF-8 byte order mark is not part of the first column's name (scene and description files
  // accept one too).
  text = stripUtf8Bom(text);
  std::size_t pos = 0;
  std::size_t line_no = 0;
  auto nextLine = [&](std::string_view& line) {
    if (pos >= text.size()) return false;
    std::size_t end = text.find('\n', pos);
    if (end == std::string_view::npos) end = text.size();
    line = trimCr(text.substr(pos, end - pos));
    pos = end + 1;
    ++line_no;
    return true;
  };

  std::string_view header;
  if (!nextLine(header) || header.empty()) {
    throw RecordingCsvError(origin, 1, 0, "expected a header line of column names, got none");
  }
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = header.find(',', start);
    const std::string_view name =
        header.substr(start, comma == std::string_view::npos ? header.npos : comma - start);
    if (name.empty()) {
      throw RecordingCsvError(origin, 1, r.columns_.size() + 1, "empty column name");
    }
    if (r.findColumn(name)) {
      throw RecordingCsvError(origin, 1, r.columns_.size() + 1,
                              "duplicate column name '" + std::string(name) + "'");
    }
    r.columns_.emplace_back(name);
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  std::vector<std::string> missing;
  for (const std::string& c : required) {
    if (!r.findColumn(c)) missing.push_back(c);
  }
  if (!missing.empty()) {
    throw RecordingCsvError(
        origin, 1, 0,
        "missing column(s) " + joinNames(missing) + " (expected " + joinNames(required) + ")");
  }

  const std::size_t n = r.columns_.size();
  r.data_.assign(n, {});
  const std::size_t estimate = text.size() / (n * 8 + 1) + 1;
  for (auto& col : r.data_)
    col.reserve(estimate);

  std::string_view line;
  std::size_t blank_line = 0;  // first blank line seen (only trailing ones are allowed)
  while (nextLine(line)) {
    if (line.empty()) {
      if (blank_line == 0) blank_line = line_no;
      continue;
    }
    if (blank_line != 0) {
      throw RecordingCsvError(origin, blank_line, 0,
                              "blank line inside the data (expected one row per line)");
    }
    const char* p = line.data();
    const char* end = line.data() + line.size();
    for (std::size_t c = 0; c < n; ++c) {
      const char* field_end = static_cast<const char*>(std::memchr(p, ',', std::size_t(end - p)));
      if (field_end == nullptr) field_end = end;
      if (c + 1 < n && field_end == end) {
        throw RecordingCsvError(origin, line_no, 0,
                                "got " + std::to_string(c + 1) + " fields, expected " +
                                    std::to_string(n) + " (one per header column)");
      }
      double v = 0.0;
      const auto res = std::from_chars(p, field_end, v);
      if (res.ec != std::errc() || res.ptr != field_end) {
        throw RecordingCsvError(origin, line_no, c + 1,
                                "(" + r.columns_[c] + "): expected a number, got " +
                                    describe(std::string_view(p, std::size_t(field_end - p))));
      }
      r.data_[c].push_back(v);
      p = field_end + 1;
    }
    if (p <= end) {
      std::size_t fields = n;
      for (const char* q = p - 1; q < end; ++q)
        fields += (*q == ',') ? 1 : 0;
      throw RecordingCsvError(origin, line_no, 0,
                              "got " + std::to_string(fields) + " fields, expected " +
                                  std::to_string(n) + " (one per header column)");
    }
    ++r.rows_;
  }
  return r;
}

std::optional<std::size_t> Recording::findColumn(std::string_view name) const {
  for (std::size_t i = 0; i < columns_.size(); ++i) {
    if (columns_[i] == name) return i;
  }
  return std::nullopt;
}

bool Recording::hasColumns(const std::vector<std::string>& names) const {
  for (const std::string& n : names) {
    if (!findColumn(n)) return false;
  }
  return true;
}

std::size_t Recording::column(std::string_view name) const {
  const auto i = findColumn(name);
  if (!i) {
    throw RecordingCsvError(
        origin_, 1, 0,
        "no column '" + std::string(name) + "' (columns: " + joinNames(columns_) + ")");
  }
  return *i;
}

Vec7 Recording::joints7(std::size_t row, std::string_view prefix) const {
  Vec7 v;
  for (int i = 0; i < 7; ++i) {
    v(i) = value(row, column(std::string(prefix) + std::to_string(i + 1)));
  }
  return v;
}

Vec6 Recording::joints6(std::size_t row, std::string_view prefix) const {
  Vec6 v;
  for (int i = 0; i < 6; ++i) {
    v(i) = value(row, column(std::string(prefix) + std::to_string(i + 1)));
  }
  return v;
}

std::vector<std::string> truthCsvColumns() {
  std::vector<std::string> c;
  for (const auto& [prefix, n] :
       {std::pair<const char*, int>{"q", 7}, {"qd", 7}, {"qdd", 7}, {"text", 6}}) {
    for (std::string& name : jointColumnNames(prefix, n))
      c.push_back(std::move(name));
  }
  return c;
}

bool Recording::hasTruth() const {
  static const std::vector<std::string> truth = truthCsvColumns();
  return hasColumns(truth);
}

double recordingRate(const Recording& r, double tolerance) {
  const std::size_t col = r.column("t");
  const std::vector<double>& t = r.values(col);
  // Data line of row k: k + 2 (the header is line 1).
  if (t.size() < 2) {
    throw RecordingCsvError(
        r.origin(), 0, 0,
        std::to_string(t.size()) + " rows (expected at least 2 samples to find the sample rate)");
  }
  for (std::size_t k = 0; k < t.size(); ++k) {
    if (!std::isfinite(t[k])) {
      throw RecordingCsvError(r.origin(), k + 2, col + 1,
                              "(t): expected a finite time, got " + std::to_string(t[k]));
    }
    if (k > 0 && !(t[k] > t[k - 1])) {
      std::ostringstream os;
      os.precision(17);
      os << "(t): time " << t[k] << " s does not increase (previous " << t[k - 1]
         << " s; expected strictly increasing times)";
      throw RecordingCsvError(r.origin(), k + 2, col + 1, os.str());
    }
  }
  // Against the first step first, so a rate change is named where it happens; then against the
  // mean step (the rate), which also catches a slow drift.
  const double first = t[1] - t[0];
  for (std::size_t k = 2; k < t.size(); ++k) {
    if (std::abs((t[k] - t[k - 1]) - first) > tolerance * first) {
      std::ostringstream os;
      os << "(t): time step " << t[k] - t[k - 1] << " s differs from the first step " << first
         << " s by more than " << 100.0 * tolerance << " % (expected a constant rate)";
      throw RecordingCsvError(r.origin(), k + 2, col + 1, os.str());
    }
  }
  const double dt = (t.back() - t.front()) / double(t.size() - 1);
  for (std::size_t k = 1; k < t.size(); ++k) {
    if (std::abs((t[k] - t[k - 1]) - dt) > tolerance * dt) {
      std::ostringstream os;
      os << "(t): time step " << t[k] - t[k - 1] << " s differs from the mean step " << dt
         << " s by more than " << 100.0 * tolerance << " % (expected a constant rate)";
      throw RecordingCsvError(r.origin(), k + 2, col + 1, os.str());
    }
  }
  return 1.0 / dt;
}

void requireFinite(const Recording& r, const std::vector<std::string>& columns) {
  std::vector<std::size_t> cols;
  cols.reserve(columns.size());
  for (const std::string& c : columns)
    cols.push_back(r.column(c));
  // Row by row, so the error names the first bad line.
  for (std::size_t k = 0; k < r.rows(); ++k) {
    for (std::size_t c : cols) {
      const double v = r.value(k, c);
      if (!std::isfinite(v)) {
        std::ostringstream os;
        os << "(" << r.columns()[c] << "): expected a finite number, got " << v;
        throw RecordingCsvError(r.origin(), k + 2, c + 1, os.str());
      }
    }
  }
}

SimulationRow Recording::simulationRow(std::size_t row) const {
  SimulationRow s;
  s.t = value(row, column("t"));
  s.qm = joints7(row, "qm");
  s.tau = joints7(row, "tau");
  s.q = joints7(row, "q");
  s.qd = joints7(row, "qd");
  s.qdd = joints7(row, "qdd");
  s.text = joints6(row, "text");
  return s;
}

}  // namespace hapticon::core
