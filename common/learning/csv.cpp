#include "cocarry/learning/csv.hpp"

#include <fstream>
#include <iomanip>
#include <istream>
#include <limits>
#include <ostream>
#include <set>

namespace cocarry::learning {
namespace {

std::string joined(const std::vector<std::string>& names) {
  std::string s;
  for (size_t i = 0; i < names.size(); ++i) s += (i ? "," : "") + names[i];
  return s;
}

}  // namespace

int CsvTable::column(const std::string& name) const {
  for (size_t i = 0; i < header.size(); ++i)
    if (header[i] == name) return static_cast<int>(i);
  throw InputError(source + ": unknown column '" + name + "' (columns: " + joined(header) + ")");
}

std::vector<int> CsvTable::columns(const std::vector<std::string>& names) const {
  std::vector<int> out;
  out.reserve(names.size());
  for (const auto& n : names) out.push_back(column(n));
  return out;
}

Eigen::MatrixXd CsvTable::select(const std::vector<int>& cols) const {
  Eigen::MatrixXd out(data.rows(), static_cast<Eigen::Index>(cols.size()));
  for (size_t j = 0; j < cols.size(); ++j) {
    if (cols[j] < 0 || cols[j] >= data.cols())
      throw InputError(source + ": column index " + std::to_string(cols[j]) + " out of range");
    out.col(static_cast<Eigen::Index>(j)) = data.col(cols[j]);
  }
  return out;
}

CsvTable parseCsv(std::istream& in, const std::string& source) {
  CsvTable t;
  t.source = source;
  std::vector<double> values;  // row-major while reading
  std::string line;
  long line_no = 0;
  bool have_header = false;
  while (std::getline(in, line)) {
    ++line_no;
    const std::string trimmed = trim(line);
    if (trimmed.empty() || trimmed[0] == '#') continue;
    const std::vector<std::string> fields = splitString(trimmed, ',');
    const std::string where = source + ":" + std::to_string(line_no);
    if (!have_header) {
      std::set<std::string> seen;
      for (size_t i = 0; i < fields.size(); ++i) {
        const std::string name = trim(fields[i]);
        const std::string col = where + ":" + std::to_string(i + 1);
        if (name.empty()) throw InputError(col + ": empty column name in header");
        if (!seen.insert(name).second) throw InputError(col + ": duplicate column name '" + name + "'");
        t.header.push_back(name);
      }
      have_header = true;
      continue;
    }
    if (fields.size() != t.header.size()) {
      throw InputError(where + ": ragged row: expected " + std::to_string(t.header.size()) +
                       " fields (as in the header), got " + std::to_string(fields.size()));
    }
    for (size_t i = 0; i < fields.size(); ++i) {
      values.push_back(parseDouble(fields[i], where + ":" + std::to_string(i + 1) + " (column '" + t.header[i] + "')"));
    }
  }
  if (!have_header) throw InputError(source + ": no header row (empty file)");
  const auto cols = static_cast<Eigen::Index>(t.header.size());
  const auto rows = static_cast<Eigen::Index>(values.size() / t.header.size());
  t.data = Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(values.data(), rows,
                                                                                                    cols);
  return t;
}

CsvTable readCsv(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError(path + ": cannot open file");
  CsvTable t = parseCsv(in, path);
  if (t.data.rows() == 0) throw InputError(path + ": no data rows after the header");
  return t;
}

void writeCsv(std::ostream& out, const std::vector<std::string>& header, const Eigen::MatrixXd& data) {
  out << joined(header) << '\n';
  const auto old_precision = out.precision(std::numeric_limits<double>::max_digits10);
  for (Eigen::Index r = 0; r < data.rows(); ++r) {
    for (Eigen::Index c = 0; c < data.cols(); ++c) out << (c ? "," : "") << data(r, c);
    out << '\n';
  }
  out.precision(old_precision);
}

}  // namespace cocarry::learning
