// Claims about the output writers (core/io.h) beside io_test.cc: a new file or a failed write
// leaves nothing temporary, numbers in CSV round-trip, matrices keep their orientation.
#include <gtest/gtest.h>

#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "epinet/core/io.h"
#include "support/temp_dir.h"

namespace epinet {
namespace {

namespace fs = std::filesystem;

using test::Slurp;

std::vector<std::string> Listing(const fs::path& dir) {
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

class IoDir : public test::TempDirTest {};

TEST_F(IoDir, NewFileAndFailureLeaveNothingBehind) {
  const fs::path file = dir_ / "a.csv";
  WriteFileAtomic(file.string(), std::string("x,y\n1,2\n"));
  EXPECT_EQ(Slurp(file), "x,y\n1,2\n");
  EXPECT_EQ(Listing(dir_), std::vector<std::string>{"a.csv"});
  const fs::path missing = dir_ / "no-such-dir" / "b.csv";
  EXPECT_THROW(WriteFileAtomic(missing.string(), "z"), std::runtime_error);
  EXPECT_EQ(Listing(dir_), std::vector<std::string>{"a.csv"});
  // Empty contents are a valid file.
  WriteFileAtomic(file.string(), "");
  EXPECT_TRUE(fs::exists(file));
  EXPECT_EQ(fs::file_size(file), 0u);
}

TEST(CsvNumber, RoundTripsAndIsShortest) {
  const double values[] = {1.0 / 3.0, 0.1, 1e-300, M_PI * 1e10, -2.5e-7, 123456789.123456789, 5e-324,
                           std::nextafter(1.0, 2.0), -0.0, 4.0};
  for (double v : values) {
    const std::string s = CsvNumber(v);
    EXPECT_EQ(std::strtod(s.c_str(), nullptr), v) << s;
  }
  EXPECT_EQ(CsvNumber(0.1), "0.1");
  EXPECT_EQ(CsvNumber(4.0), "4");
  EXPECT_EQ(CsvNumber(std::nextafter(1.0, 2.0)), "1.0000000000000002");
  EXPECT_EQ(CsvNumber(std::numeric_limits<double>::quiet_NaN()), "nan");
  EXPECT_EQ(CsvNumber(std::numeric_limits<double>::infinity()), "inf");
  EXPECT_EQ(CsvNumber(-std::numeric_limits<double>::infinity()), "-inf");
}

TEST(MatrixJson, KeepsRowsAndColumns) {
  Eigen::MatrixXd M(2, 3);
  M << 1, 2, 3, 4, 5, 6.5;
  const nlohmann::json j = MatrixToJson(M);
  ASSERT_EQ(j.size(), 2u);
  ASSERT_EQ(j[0].size(), 3u);
  EXPECT_EQ(j[1][2].get<double>(), 6.5);
  EXPECT_EQ(j[0][1].get<double>(), 2.0);
  Eigen::MatrixXd S(3, 3);
  S << 1, 2, 3, 4, 5, 6, 7, 8, 9;
  EXPECT_EQ(MatrixFromJson(MatrixToJson(S)), S);
  EXPECT_EQ(MatrixFromJson(MatrixToJson(M)), M);
  EXPECT_THROW(MatrixFromJson(nlohmann::json::parse("[[1, 2], [3]]")), std::invalid_argument);
  EXPECT_THROW(MatrixFromJson(nlohmann::json::parse("[[1, null]]")), std::invalid_argument);
}

}  // namespace
}  // namespace epinet
