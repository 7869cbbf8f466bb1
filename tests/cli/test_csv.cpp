// Particle CSV parsing and number formatting, in-process.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "csv.hpp"
#include "options.hpp"

namespace sphx::cli {
namespace {

std::filesystem::path writeTemp(const std::string& name, const std::string& text) {
  const auto path = std::filesystem::temp_directory_path() / ("sphx_csv_" + std::to_string(::getpid()) + name);
  std::ofstream(path, std::ios::binary) << text;
  return path;
}

TEST(Csv, ReadsColumnsByNameInAnyOrderAndIgnoresOthers) {
  const auto p = writeTemp("a.csv", "\xEF\xBB\xBFid, z ,mass,x,y\r\n0,3,1,1,2\r\n\r\n1,-6e-1,1,+4,5.5\n");
  const Positions x = readParticlesCsv(p);
  ASSERT_EQ(x.cols(), 2);
  EXPECT_EQ(x.col(0), Vec3(1, 2, 3));
  EXPECT_EQ(x.col(1), Vec3(4, 5.5, -0.6));
  std::filesystem::remove(p);
}

TEST(Csv, ErrorsNameTheFileAndTheLine) {
  const auto expectError = [](const std::string& text, const std::string& needle) {
    const auto p = writeTemp("b.csv", text);
    try {
      readParticlesCsv(p);
      ADD_FAILURE() << "no error for: " << text;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(p.string()), std::string::npos) << e.what();
    }
    std::filesystem::remove(p);
  };
  expectError("", "empty");
  expectError("x,y,z\n", "no particles");
  expectError("x,y\n1,2\n", "no column 'z'");
  expectError("x,y,z\n1,2,3\n1,2\n", ":3: expected 3 fields");
  expectError("x,y,z\n1,2,abc\n", ":2: column 'z': 'abc' is not a number");
  expectError("x,y,z\n1,inf,3\n", ":2: column 'y': 'inf' is not a finite number");
  expectError("x,y,z\n1,nan,3\n", "is not a finite number");
  expectError("x,y,z\n1,,3\n", "'' is not a number");
  expectError("x,y,z,x\n1,2,3,4\n", "twice");
}

TEST(Csv, NumbersRoundTripWithSeventeenDigits) {
  for (const double v : {0.1, 1.0 / 3.0, -2.5e-300, 6.02214076e23, 0.0}) {
    const std::string s = formatNumber(v);
    EXPECT_EQ(std::stod(s), v) << s;
  }
  EXPECT_EQ(formatNumber(0.1), "0.10000000000000001");
  EXPECT_EQ(formatNumber(std::nan("")), "nan");
}

TEST(Options, RealsAcceptFractions) {
  EXPECT_DOUBLE_EQ(parseReal("5/3"), 5.0 / 3.0);
  EXPECT_DOUBLE_EQ(parseReal("1e-3"), 1e-3);
  EXPECT_THROW(parseReal("1/0"), UsageError);
  EXPECT_THROW(parseReal("x"), UsageError);
  EXPECT_THROW(parseReal("inf"), UsageError);
  EXPECT_EQ(parseIdList("3,0,17"), (IdList{3, 0, 17}));
  EXPECT_THROW(parseIdList("1,,2"), UsageError);
  EXPECT_THROW(parseIdList("-1"), UsageError);
}

}  // namespace
}  // namespace sphx::cli
