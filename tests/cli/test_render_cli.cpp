// `sphx render` end to end (label "render": it needs Xvfb, which it starts itself when there is no
// display): a PNG and its CSV from a scene or a preset, with DISPLAY unset, and clean refusals.
#include <gtest/gtest.h>

#include "cli_fixture.hpp"
#include "image.hpp"
#include "sphx/sampler.hpp"

#include <sstream>

namespace sphx::cli {
namespace {

bool isPng(const fs::path& p) { return slurp(p).rfind("\x89PNG\r\n\x1a\n", 0) == 0; }

TEST_F(Cli, RenderWorksWithNoDisplayAtAll) {
  const CliRun r = sphx("render --scene shell-stats --N 2000 --per-shell 8 --h-values 40 --size 640x400 --out " +
                        quote(file("s.png").string()) + " --data " + quote(file("s.csv").string()) ,
                        /*withoutDisplay=*/true);
  ASSERT_EQ(r.code, 0) << r.err << r.out;
  ASSERT_TRUE(isPng(file("s.png")));
  const scenes::Image img = scenes::readPng(file("s.png"));
  EXPECT_EQ(img.width, 640);
  EXPECT_EQ(img.height, 400);
  // The CSV has a header and one row per probe (3 shells × 8).
  const std::string csv = slurp(file("s.csv"));
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 1 + 3 * 8);
  EXPECT_EQ(csv.rfind("shell,index,id,r_over_rc,h,e_r,e_mod,e_dir,cos_theta,n_ngb_percent\n", 0), 0U);
  EXPECT_EQ(listing(), (std::vector<std::string>{"s.csv", "s.png"}));  // nothing else left behind
}

TEST_F(Cli, RenderAPresetIsTheSceneWithThePapersParameters) {
  const CliRun r = sphx("render --preset fig9 --N 2000 --h-values 40 --size 600x400 --out " + quote(file("f.png").string()) +
                        " --data " + quote(file("f.csv").string()));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(isPng(file("f.png")));
  EXPECT_EQ(slurp(file("f.csv")).rfind("id,r_over_rc,h_over_rc,e_r,e_mod,e_dir,n_ngb\n", 0), 0U);
  // The paper's fig. 9: error-vs-h at r_c = 0.5, γ = 5/3, 10 particles, seed 1. Asking for that scene
  // with those values by hand gives the very same numbers.
  const CliRun s = sphx("render --scene error-vs-h --rc 0.5 --gamma 5/3 --seed 1 --N 2000 --h-values 40 --size 600x400 --out " +
                        quote(file("s.png").string()) + " --data " + quote(file("s.csv").string()));
  ASSERT_EQ(s.code, 0) << s.err;
  EXPECT_EQ(slurp(file("f.csv")), slurp(file("s.csv")));
  const CliRun t = sphx("render --scene error-vs-h --rc 0.25 --N 2000 --h-values 40 --size 600x400 --out " +
                        quote(file("t.png").string()) + " --data " + quote(file("t.csv").string()));
  ASSERT_EQ(t.code, 0) << t.err;
  EXPECT_NE(slurp(file("f.csv")), slurp(file("t.csv")));  // r_c = 0.25 is not fig. 9's
}

TEST_F(Cli, RenderRefusesBadInputAndWritesNothing) {
  const std::string out = " --out " + quote(file("x.png").string());
  struct Case {
    std::string args;
    int code;
    std::string says;
  };
  const std::vector<Case> cases = {
      {"render --scene nope" + out, 2, "unknown scene 'nope'"},
      {"render --preset fig99" + out, 2, "no preset 'fig99'"},
      {"render --scene overlay --preset fig3" + out, 2, "exactly one of"},
      {"render --scene overlay" + std::string(), 2, "--out"},
      {"render --scene overlay --size 12x" + out, 2, "--size"},
      {"render --scene overlay --method best" + out, 2, "unknown method"},
      {"render --scene overlay --gamma -1" + out, 2, "gamma"},
      {"render --scene overlay --N 50" + out, 2, "--N"},
      {"render --scene overlay --out /nonexistent/dir/x.png", 1, "/nonexistent/dir/x.png"},
      // fig. 3 at N = 10⁴ needs about 170 MB: refused before the sweep, with the estimate and the limit
      {"render --preset fig3 --memory-limit 50M" + out, 2, "more than the 50 MB available (--memory-limit)"},
      {"render --preset fig3 --memory-limit much" + out, 2, "--memory-limit"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.args);
    const CliRun r = sphx(c.args);
    EXPECT_EQ(r.code, c.code);
    EXPECT_NE(r.err.find(c.says), std::string::npos) << r.err;
    EXPECT_TRUE(listing().empty());
  }
  // A bad preset file names itself and what is wrong.
  write("bad.json", R"({"scene": "overlay", "params": {"rc": "zero"}})");
  const CliRun r = sphx("render --preset " + quote(file("bad.json").string()) + out);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("bad.json: 'rc' must be a number"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(file("x.png")));
}

// render --kernel m5: a picture, and numbers that are M5's: each probe's N_n at its optimal h counts the
// other particles within 2.5h (M5's support; counted here from the sample itself), where M4 counts to 2h.
// A preset keeps its kernel unless --kernel is given.
TEST_F(Cli, RenderTakesAKernel) {
  const std::string args = "render --scene shell-stats --N 2000 --per-shell 8 --h-values 40 --size 640x400";
  const CliRun r = sphx(args + " --kernel m5 --out " + quote(file("m5.png").string()) + " --data " +
                        quote(file("m5.csv").string()));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(isPng(file("m5.png")));
  const Positions x = samplePlummer(PlummerModel(0.25), 2000, 1);
  std::istringstream csv(slurp(file("m5.csv")));
  std::string line;
  std::getline(csv, line);
  ASSERT_EQ(line, "shell,index,id,r_over_rc,h,e_r,e_mod,e_dir,cos_theta,n_ngb_percent");
  int rows = 0, differFromM4 = 0;
  while (std::getline(csv, line)) {
    std::vector<std::string> cell;
    std::stringstream ss(line);
    for (std::string c; std::getline(ss, c, ',');) cell.push_back(c);
    ASSERT_EQ(cell.size(), 10U) << line;
    const auto id = static_cast<Eigen::Index>(std::stol(cell[2]));
    const double h = std::stod(cell[4]);
    int within25 = 0, within2 = 0;
    for (Eigen::Index j = 0; j < x.cols(); ++j) {
      if (j == id) continue;
      const double d = (x.col(j) - x.col(id)).norm();
      within25 += d < 2.5 * h;
      within2 += d < 2.0 * h;
    }
    EXPECT_EQ(std::llround(std::stod(cell[9]) * 2000 / 100.0), within25) << line;
    differFromM4 += within2 != within25;
    ++rows;
  }
  EXPECT_EQ(rows, 3 * 8);
  EXPECT_GT(differFromM4, 0);
  const CliRun m4 = sphx(args + " --out " + quote(file("m4.png").string()) + " --data " + quote(file("m4.csv").string()));
  ASSERT_EQ(m4.code, 0) << m4.err;
  EXPECT_NE(slurp(file("m4.csv")), slurp(file("m5.csv")));
  // A session or preset's kernel is kept, and --kernel overrides it.
  write("k.json", R"({"scene": "shell-stats", "params": {"N": 2000, "per_shell": 8, "h_values": 40, "kernel": "m5"}})");
  const CliRun p = sphx("render --preset " + quote(file("k.json").string()) + " --size 640x400 --out " +
                        quote(file("p.png").string()) + " --data " + quote(file("p.csv").string()));
  ASSERT_EQ(p.code, 0) << p.err;
  EXPECT_EQ(slurp(file("p.csv")), slurp(file("m5.csv")));
  const CliRun o = sphx("render --preset " + quote(file("k.json").string()) + " --kernel m4 --size 640x400 --out " +
                        quote(file("o.png").string()) + " --data " + quote(file("o.csv").string()));
  ASSERT_EQ(o.code, 0) << o.err;
  EXPECT_EQ(slurp(file("o.csv")), slurp(file("m4.csv")));
}

TEST_F(Cli, RenderListsScenesAndPresets) {
  const CliRun r = sphx("render --list");
  ASSERT_EQ(r.code, 0);
  for (const char* s : {"scene  overlay", "scene  error-vs-time", "preset fig1 ", "preset fig13 "})
    EXPECT_NE(r.out.find(s), std::string::npos) << s;
}

}  // namespace
}  // namespace sphx::cli
