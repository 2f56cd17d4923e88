// SPDX-License-Identifier: MIT
#pragma once
// Recording CSV files: the format of `hapticon-cli simulate` and of the engine's recorder.
//
// Format: one header line of comma-separated column names, then one line per control step of
// comma-separated numbers (the shortest decimal form that reads back to the same double, so a
// file round-trips bit for bit). Column conventions (SI units, joints 1-7, joint 7 the gripper):
//   t [s], qm1..qm7 measured positions [rad], tau1..tau7 motor torques [N·m],
//   ground truth: q1..q7 [rad], qd1..qd7 [rad/s], qdd1..qdd7 [rad/s²] (forward dynamics at the
//   row's state, time and torque), text1..text6 external torque on joints 1-6 [N·m];
// other writers (the engine's recorder) add columns after these. Readers look columns up by name.
//
// Threads: a CsvWriter or a Recording belongs to one thread; neither is for the real-time loop
// (the writer does file I/O, the reader allocates).

#include <cstddef>
#include <cstdio>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "hapticon/core/model/types.hpp"

namespace hapticon::core {

// prefix + 1..count, e.g. jointColumnNames("qm", 7) = {"qm1", ..., "qm7"}.
std::vector<std::string> jointColumnNames(std::string_view prefix, int count);
// The 42 columns of `simulate`, in order:
//   t,qm1..qm7,tau1..tau7,q1..q7,qd1..qd7,qdd1..qdd7,text1..text6
std::vector<std::string> simulationCsvColumns();
// The columns an estimator needs: t, qm1..qm7, tau1..tau7.
std::vector<std::string> recordingInputColumns();

// One row of the `simulate` format.
struct SimulationRow {
  double t = 0.0;            // [s]
  Vec7 qm = Vec7::Zero();    // measured [rad]
  Vec7 tau = Vec7::Zero();   // motor torques [N·m], held over [t, t + T)
  Vec7 q = Vec7::Zero();     // true [rad]
  Vec7 qd = Vec7::Zero();    // true [rad/s]
  Vec7 qdd = Vec7::Zero();   // true [rad/s²]
  Vec6 text = Vec6::Zero();  // external torque on joints 1-6 [N·m]
};

// Error reading or writing a recording. what() names the file and, when they apply, the line
// (1-based) and the column (1-based field number and its name), and what was expected, e.g.
//   "run.csv: line 12, column 5 (qm4): expected a number, got 'abc'"
class RecordingCsvError : public std::runtime_error {
 public:
  RecordingCsvError(std::string file, std::size_t line, std::size_t column, std::string message);
  const std::string& file() const { return file_; }
  std::size_t line() const { return line_; }      // 0: not about one line
  std::size_t column() const { return column_; }  // 0: not about one field

 private:
  std::string file_;
  std::size_t line_;
  std::size_t column_;
};

// Fast buffered writer: fields are formatted with std::to_chars into a large buffer that goes
// to the file in big writes.
class CsvWriter {
 public:
  // Creates (truncates) `path` and writes the header. Throws RecordingCsvError if the file
  // cannot be opened or a column name is empty or holds a comma, quote or line break.
  CsvWriter(const std::string& path, std::vector<std::string> columns,
            std::size_t buffer_bytes = std::size_t(1) << 20);
  ~CsvWriter();  // closes; errors are lost: call close() to see them
  CsvWriter(const CsvWriter&) = delete;
  CsvWriter& operator=(const CsvWriter&) = delete;

  // Appends the next field of the current row.
  void add(double v);
  template <typename Derived>
  void add(const Eigen::MatrixBase<Derived>& v) {
    for (Eigen::Index i = 0; i < v.size(); ++i)
      add(double(v(i)));
  }
  // Ends the current row. Throws std::logic_error if it does not have one field per column.
  void endRow();
  // A whole row of `simulate` (needs the 42 simulationCsvColumns()).
  void writeRow(const SimulationRow& row);

  void flush();  // hands the buffer to the OS; throws RecordingCsvError on a write error
  void close();  // flush and close; idempotent; throws RecordingCsvError on error

  const std::vector<std::string>& columns() const { return columns_; }
  std::size_t rows() const { return rows_; }
  const std::string& path() const { return path_; }

 private:
  void writeOut();
  [[noreturn]] void fail(const std::string& what) const;

  std::string path_;
  std::vector<std::string> columns_;
  std::FILE* file_ = nullptr;
  std::vector<char> buffer_;
  std::size_t used_ = 0;
  std::size_t fields_ = 0;  // in the current row
  std::size_t rows_ = 0;
};

// A recording read into memory, column-major, columns looked up by name.
class Recording {
 public:
  // Reads a file. Every column named in `required` must be present (else RecordingCsvError
  // naming the missing ones). Every field must be a number ("nan" and "inf" are accepted) and
  // every line must have one field per header column; blank lines at the end are ignored.
  static Recording read(const std::string& path, const std::vector<std::string>& required = {});
  // The same from text; `origin` names it in errors.
  static Recording parse(std::string_view text, const std::string& origin,
                         const std::vector<std::string>& required = {});

  const std::string& origin() const { return origin_; }
  const std::vector<std::string>& columns() const { return columns_; }
  std::size_t rows() const { return rows_; }
  std::optional<std::size_t> findColumn(std::string_view name) const;
  bool hasColumns(const std::vector<std::string>& names) const;
  // Index of a column; throws RecordingCsvError naming the file and the column.
  std::size_t column(std::string_view name) const;
  // All values of a column (by index or name).
  const std::vector<double>& values(std::size_t column) const { return data_[column]; }
  const std::vector<double>& values(std::string_view name) const { return data_[column(name)]; }
  double value(std::size_t row, std::size_t column) const { return data_[column][row]; }
  // prefix1..prefix7 (or 6) of one row, e.g. joints7(k, "qm"); throws if a column is missing.
  Vec7 joints7(std::size_t row, std::string_view prefix) const;
  Vec6 joints6(std::size_t row, std::string_view prefix) const;
  // Whether the ground-truth columns of `simulate` are all present.
  bool hasTruth() const;
  // A row of the `simulate` format (needs all its columns).
  SimulationRow simulationRow(std::size_t row) const;

 private:
  std::string origin_;
  std::vector<std::string> columns_;
  std::vector<std::vector<double>> data_;  // [column][row]
  std::size_t rows_ = 0;
};

// The sample rate of a recording [Hz] from its column t: (rows - 1) / (t_last - t_first), the
// rate `hapticon-cli estimate` and the replay backend both run at. Throws RecordingCsvError
// naming the line and the column t of the first time that does not increase, or whose step
// differs from the first step or from the mean step by more than `tolerance` (a fraction of it:
// a rate change), or when there are fewer than 2 rows.
double recordingRate(const Recording& recording, double tolerance = 0.01);
// Throws RecordingCsvError naming the line and column of the first value that is not finite
// (NaN or infinite) in the named columns (each must exist).
void requireFinite(const Recording& recording, const std::vector<std::string>& columns);
// The ground-truth columns of `simulate`: q1..q7, qd1..qd7, qdd1..qdd7, text1..text6.
std::vector<std::string> truthCsvColumns();

}  // namespace hapticon::core
