#include "cocarry/util/parse.hpp"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <sstream>

namespace cocarry {

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r\n");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r\n");
  return s.substr(b, e - b + 1);
}

double parseDouble(const std::string& text, const std::string& what) {
  const std::string t = trim(text);
  if (t.empty()) throw InputError(what + ": empty value where a number was expected");
  errno = 0;
  char* end = nullptr;
  const double v = std::strtod(t.c_str(), &end);
  if (end == t.c_str() || *end != '\0') throw InputError(what + ": '" + t + "' is not a number");
  if (errno == ERANGE || !std::isfinite(v)) throw InputError(what + ": '" + t + "' is not a finite number");
  return v;
}

long long parseInt(const std::string& text, const std::string& what) {
  const std::string t = trim(text);
  if (t.empty()) throw InputError(what + ": empty value where an integer was expected");
  errno = 0;
  char* end = nullptr;
  const long long v = std::strtoll(t.c_str(), &end, 10);
  if (end == t.c_str() || *end != '\0') throw InputError(what + ": '" + t + "' is not an integer");
  if (errno == ERANGE) throw InputError(what + ": '" + t + "' is out of range");
  return v;
}

std::vector<std::string> splitString(const std::string& text, char sep) {
  std::vector<std::string> out;
  std::string field;
  std::istringstream in(text);
  while (std::getline(in, field, sep)) out.push_back(field);
  if (!text.empty() && text.back() == sep) out.emplace_back();
  return out;
}

std::vector<double> parseDoubleList(const std::string& text, const std::string& what, int expected, char sep) {
  const auto fields = splitString(text, sep);
  if (expected >= 0 && static_cast<int>(fields.size()) != expected) {
    throw InputError(what + ": expected " + std::to_string(expected) + " values, got " + std::to_string(fields.size()));
  }
  std::vector<double> out;
  out.reserve(fields.size());
  for (size_t i = 0; i < fields.size(); ++i)
    out.push_back(parseDouble(fields[i], what + "[" + std::to_string(i) + "]"));
  return out;
}

}  // namespace cocarry
