// `sphx render --scene kernel-comparison` against `sphx sweep --kernel K --optima` (label "render"): the
// scene's table (six studies on one sample, one sort of the neighbourhoods shared among them) gives every
// kernel's E_r-optimal h, N_n and least E_r exactly as the command line's sweep of that kernel alone does,
// from the particles it reads back from `sphx sample` (17 digits: the same positions).
#include <gtest/gtest.h>

#include <map>
#include <sstream>

#include "cli_fixture.hpp"
#include "sphx/kernel.hpp"

namespace sphx::cli {
namespace {

using Rows = std::vector<std::map<std::string, std::string>>;

// A CSV as rows of header → cell.
Rows readCsv(const std::string& text) {
  std::istringstream in(text);
  std::string line;
  std::getline(in, line);
  std::vector<std::string> header;
  std::stringstream hs(line);
  for (std::string c; std::getline(hs, c, ',');) header.push_back(c);
  Rows rows;
  while (std::getline(in, line)) {
    std::map<std::string, std::string> row;
    std::stringstream ss(line);
    std::size_t i = 0;
    for (std::string c; std::getline(ss, c, ',') && i < header.size(); ++i) row[header[i]] = c;
    EXPECT_EQ(i, header.size()) << line;
    rows.push_back(std::move(row));
  }
  return rows;
}

TEST_F(Cli, KernelComparisonGivesEachKernelsSweepOptima) {
  const std::string sample = " --N 2000 --rc 0.25 --seed 1";
  ASSERT_EQ(sphx("sample" + sample + " --out " + quote(file("p.csv").string())).code, 0);
  const CliRun r = sphx("render --scene kernel-comparison" + sample + " --gamma 5/3 --per-shell 5 --h-values 60 --cost pairs "
                        "--size 600x400 --quiet --out " + quote(file("k.png").string()) + " --data " +
                        quote(file("k.csv").string()));
  ASSERT_EQ(r.code, 0) << r.err;
  const Rows scene = readCsv(slurp(file("k.csv")));
  for (const KernelKind kernel : kKernelKinds) {
    const std::string name = kernelName(kernel);
    SCOPED_TRACE(name);
    const CliRun s = sphx("sweep --particles " + quote(file("p.csv").string()) +
                          " --rc 0.25 --gamma 5/3 --probes-per-shell 5 --h-values 60 --quiet --kernel " + name +
                          " --out " + quote(file("c.csv").string()) + " --optima " + quote(file("o.csv").string()));
    ASSERT_EQ(s.code, 0) << s.err;
    const Rows optima = readCsv(slurp(file("o.csv")));
    Rows mine;
    for (const auto& row : scene)
      if (row.at("record") == "optimum" && row.at("kernel") == name) mine.push_back(row);
    ASSERT_EQ(mine.size(), optima.size());
    ASSERT_EQ(optima.size(), 15U);
    for (std::size_t q = 0; q < optima.size(); ++q) {
      EXPECT_EQ(std::stod(mine[q].at("id")), std::stod(optima[q].at("id")));
      EXPECT_EQ(std::stod(mine[q].at("h")), std::stod(optima[q].at("h_Er")));  // exactly: the same stages' numbers
      EXPECT_EQ(std::stod(mine[q].at("n_ngb")), std::stod(optima[q].at("n_ngb_Er")));
      EXPECT_EQ(std::stod(mine[q].at("e_r")), std::stod(optima[q].at("E_r_at_Er")));
    }
  }
}

TEST_F(Cli, RenderListsTheKernelComparisonSceneAndPreset) {
  const CliRun r = sphx("render --list");
  ASSERT_EQ(r.code, 0);
  EXPECT_NE(r.out.find("scene  kernel-comparison"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("preset kernel-comparison "), std::string::npos) << r.out;
}

}  // namespace
}  // namespace sphx::cli
