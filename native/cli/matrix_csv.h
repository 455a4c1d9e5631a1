// The CSV of a matrix between two shape sets that `lfd-matrix` and `match` write: a header row (an
// empty first cell, then the column set's file names), then one row per file of the row set (its
// name, then its values). File names are quoted where they need it.
#pragma once

#include <functional>
#include <sstream>
#include <string>
#include <vector>

namespace autodt::cli {

inline std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

// cell(i, j): the text of row i, column j.
inline std::string matrix_csv(const std::vector<std::string>& rows, const std::vector<std::string>& columns,
                              const std::function<std::string(std::size_t, std::size_t)>& cell) {
  std::ostringstream csv;
  for (const auto& name : columns) csv << "," << csv_field(name);
  csv << "\n";
  for (std::size_t i = 0; i < rows.size(); ++i) {
    csv << csv_field(rows[i]);
    for (std::size_t j = 0; j < columns.size(); ++j) csv << "," << cell(i, j);
    csv << "\n";
  }
  return csv.str();
}

}  // namespace autodt::cli
