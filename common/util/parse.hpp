#pragma once
// Strict parsing of numbers and number lists from user input (command line, CSV, config).
// Every function throws cocarry::InputError (util/error.hpp) with a message naming what was wrong.
#include <string>
#include <vector>

#include "cocarry/util/error.hpp"

namespace cocarry {

// Parses a whole string as a finite double ("1e-3", "-2"); rejects trailing junk, empty, nan, inf.
double parseDouble(const std::string& text, const std::string& what);
long long parseInt(const std::string& text, const std::string& what);
// Splits on `sep`, parses each field with parseDouble. `expected` < 0 accepts any count.
std::vector<double> parseDoubleList(const std::string& text, const std::string& what, int expected = -1,
                                    char sep = ',');
std::vector<std::string> splitString(const std::string& text, char sep);
std::string trim(const std::string& s);

}  // namespace cocarry
