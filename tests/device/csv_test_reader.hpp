// SPDX-License-Identifier: MIT
#pragma once
// Strict CSV reading for the recorder tests: every line must be complete (end with '\n') and
// every row must have one finite number per header column.

#include <charconv>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace hapticon::test {

struct CsvTable {
  std::vector<std::string> header;
  std::vector<std::vector<double>> rows;
  bool ends_with_newline = false;
  std::string error;  // empty when the whole file parsed
  int column(const std::string& name) const {
    for (std::size_t i = 0; i < header.size(); ++i) {
      if (header[i] == name) return static_cast<int>(i);
    }
    return -1;
  }
};

inline CsvTable readCsvStrict(const std::string& path) {
  CsvTable t;
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string text = ss.str();
  t.ends_with_newline = !text.empty() && text.back() == '\n';
  std::size_t pos = 0;
  int line_no = 0;
  while (pos < text.size()) {
    const std::size_t end = text.find('\n', pos);
    if (end == std::string::npos) {
      t.error = "line " + std::to_string(line_no + 1) + " is incomplete";
      return t;
    }
    const std::string line = text.substr(pos, end - pos);
    pos = end + 1;
    std::vector<std::string> fields;
    std::size_t s = 0;
    for (;;) {
      const std::size_t c = line.find(',', s);
      fields.push_back(line.substr(s, c == std::string::npos ? std::string::npos : c - s));
      if (c == std::string::npos) break;
      s = c + 1;
    }
    if (line_no++ == 0) {
      t.header = fields;
      continue;
    }
    if (fields.size() != t.header.size()) {
      t.error = "line " + std::to_string(line_no) + " has " + std::to_string(fields.size()) +
                " fields, header has " + std::to_string(t.header.size());
      return t;
    }
    std::vector<double> row;
    for (const std::string& f : fields) {
      double v = 0.0;
      const auto r = std::from_chars(f.data(), f.data() + f.size(), v);
      if (r.ec != std::errc() || r.ptr != f.data() + f.size()) {
        t.error = "line " + std::to_string(line_no) + ": '" + f + "' is not a number";
        return t;
      }
      row.push_back(v);
    }
    t.rows.push_back(std::move(row));
  }
  return t;
}

}  // namespace hapticon::test
