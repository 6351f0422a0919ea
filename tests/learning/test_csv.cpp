#include <gtest/gtest.h>

#include <sstream>

#include "cocarry/learning/csv.hpp"

namespace cocarry::learning {
namespace {

std::string errorOf(const std::string& text) {
  std::istringstream in(text);
  try {
    parseCsv(in, "data.csv");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(Csv, ParsesHeaderAndRows) {
  std::istringstream in("z, dz ,f_z\r\n# comment\n0.1,2,-3e-1\n\n4,5,6\n");
  const CsvTable t = parseCsv(in, "x.csv");
  ASSERT_EQ(t.header, (std::vector<std::string>{"z", "dz", "f_z"}));
  ASSERT_EQ(t.data.rows(), 2);
  EXPECT_EQ(t.data(0, 0), 0.1);
  EXPECT_EQ(t.data(0, 2), -0.3);
  EXPECT_EQ(t.data(1, 1), 5.0);
  EXPECT_EQ(t.column("f_z"), 2);
  const Eigen::MatrixXd s = t.select(t.columns({"f_z", "z"}));
  EXPECT_EQ(s(1, 0), 6.0);
  EXPECT_EQ(s(1, 1), 4.0);
}

TEST(Csv, RaggedRowNamesFileAndLine) {
  const std::string e = errorOf("a,b,c\n1,2,3\n1,2\n");
  EXPECT_NE(e.find("data.csv:3"), std::string::npos) << e;
  EXPECT_NE(e.find("ragged"), std::string::npos) << e;
  EXPECT_NE(errorOf("a,b\n1,2,3\n").find("data.csv:2"), std::string::npos);
  EXPECT_NE(errorOf("a,b\n1,2,\n").find("data.csv:2"), std::string::npos);
}

TEST(Csv, NonNumberNamesLineColumnAndHeader) {
  const std::string e = errorOf("a,b,c\n1,2,3\n4,x5,6\n");
  EXPECT_NE(e.find("data.csv:3:2"), std::string::npos) << e;
  EXPECT_NE(e.find("'b'"), std::string::npos) << e;
  EXPECT_NE(errorOf("a,b\n1,nan\n").find("data.csv:2:2"), std::string::npos);
  EXPECT_NE(errorOf("a,b\n1,\n").find("data.csv:2:2"), std::string::npos);
  EXPECT_NE(errorOf("a,b\n1,1e999\n").find("data.csv:2:2"), std::string::npos);
}

TEST(Csv, BadHeaderAndUnknownColumn) {
  EXPECT_NE(errorOf("a,,c\n1,2,3\n").find("data.csv:1:2"), std::string::npos);
  EXPECT_NE(errorOf("a,b,a\n1,2,3\n").find("duplicate"), std::string::npos);
  EXPECT_NE(errorOf("").find("no header"), std::string::npos);
  std::istringstream in("a,b\n1,2\n");
  const CsvTable t = parseCsv(in, "data.csv");
  try {
    t.column("q");
    FAIL() << "expected InputError";
  } catch (const InputError& err) {
    const std::string m = err.what();
    EXPECT_NE(m.find("data.csv"), std::string::npos);
    EXPECT_NE(m.find("'q'"), std::string::npos);
  }
  EXPECT_THROW(readCsv("/nonexistent/file.csv"), InputError);
}

TEST(Csv, WriteReadRoundTripIsExact) {
  Eigen::MatrixXd m(3, 2);
  m << 0.1, 1.0 / 3.0, -2.718281828459045e-300, 6.02214076e23, 1e-17, -0.0;
  std::stringstream s;
  writeCsv(s, {"p", "q"}, m);
  const CsvTable t = parseCsv(s, "mem");
  ASSERT_EQ(t.data.rows(), 3);
  for (Eigen::Index i = 0; i < m.size(); ++i) EXPECT_EQ(t.data(i), m(i));
}

}  // namespace
}  // namespace cocarry::learning
