#pragma once
// Strict reading/writing of numeric CSV files with a header row (training data, GMR queries).
#include <Eigen/Dense>
#include <iosfwd>
#include <string>
#include <vector>

#include "cocarry/util/parse.hpp"

namespace cocarry::learning {

/// A numeric table read from CSV: one named column per field, one row per sample.
struct CsvTable {
  std::string source;               ///< file name (or stream label) used in error messages
  std::vector<std::string> header;  ///< column names, trimmed, unique, non-empty
  Eigen::MatrixXd data;             ///< rows = samples, cols = header fields (units as in the file)

  /// Index of column `name`; throws InputError naming the source and listing the known columns.
  int column(const std::string& name) const;
  /// Indices of several columns (see column()).
  std::vector<int> columns(const std::vector<std::string>& names) const;
  /// Copy of the selected columns, in the given order.
  Eigen::MatrixXd select(const std::vector<int>& cols) const;
};

/// Parses CSV text: first non-empty, non-'#' line is the header; every other non-empty line must have
/// exactly as many comma-separated fields, each a finite number (cocarry::parseDouble). Blank lines and
/// lines starting with '#' are skipped. Errors throw cocarry::InputError as "source:line:col: message"
/// (line and column 1-based; column = field number, followed by the header name).
CsvTable parseCsv(std::istream& in, const std::string& source);
/// Reads a CSV file (see parseCsv); throws InputError if the file cannot be opened or has no data rows.
CsvTable readCsv(const std::string& path);
/// Writes a header row and rows of `data` with 17 significant digits (exact double round trip).
void writeCsv(std::ostream& out, const std::vector<std::string>& header, const Eigen::MatrixXd& data);

}  // namespace cocarry::learning
