// `sphx reproduce --quick` end to end (label "render"): every figure and the report appear, the claims
// table has a verdict for each claim, an interrupted run changes nothing, a second run replaces the
// report, and an unwritable folder is refused.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>

#include <chrono>
#include <map>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "cli_fixture.hpp"
#include "sphx/kernel.hpp"

namespace sphx::cli {
namespace {

const std::vector<std::string> kFiles = {"claims.csv", "error-vs-time.png", "fig01.png", "fig02.png", "fig03.png",
                                         "fig04.png", "fig05.png", "fig06.png", "fig07.png", "fig08.png", "fig09.png",
                                         "fig10.png", "fig11.png", "fig12.png", "fig13.png", "kernels.csv",
                                         "report.html", "report.md", "stability.csv"};

std::vector<std::string> namesIn(const fs::path& dir) {
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

TEST_F(Cli, ReproduceQuickWritesEveryFigureTheClaimsAndTheReport) {
  const auto t0 = std::chrono::steady_clock::now();
  const CliRun r = sphx("reproduce --quick --N 2000 --out " + quote(file("out").string()));
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_LT(seconds, 60.0);  // the quick mode is for CI
  EXPECT_EQ(namesIn(file("out")), kFiles);
  const std::string csv = slurp(file("out") / "claims.csv");
  EXPECT_EQ(csv.rfind("id,claim,measured,verdict,definition\n", 0), 0U);
  for (const char* id : {"emod_neighbours_10pct", "edir_at_2hopt", "dk_cost_k2", "dk_cost_cbrt2", "dk_same_error_under_2x",
                         "best_er_middle_shell", "error_falls_with_rc", "monte_carlo_bias", "emod_neighbours_lowest-er",
                         "emod_neighbours_smallest-h", "emod_neighbours_nearest-er"})
    EXPECT_NE(csv.find(std::string("\n") + id + ","), std::string::npos) << id;
  // Every claim says which optimum it rests on.
  EXPECT_NE(csv.find("global optima (every h > 0); h_opt(E_mod): crossing |a| = |e| nearest the E_r optimum"),
            std::string::npos);
  // With one seed per sample, r_c only scales it: E_r cannot depend on r_c, and the report says so.
  EXPECT_NE(csv.find("no change with r_c"), std::string::npos);
  const std::string html = slurp(file("out") / "report.html");
  for (const std::string& f : kFiles) {
    if (f.find(".png") != std::string::npos) {
      EXPECT_NE(html.find("src=\"" + f + "\""), std::string::npos) << f;
    }
  }
  EXPECT_NE(r.err.find("[14/14] error-vs-time.png"), std::string::npos);  // progress on the terminal
  // Every stiff or extreme case is finite or flagged, and each appears in stability.csv.
  const std::string st = slurp(file("out") / "stability.csv");
  EXPECT_EQ(st.find(",no,"), std::string::npos) << st;
  for (const char* c : {"h -> 0 (no neighbours)", "a particle exactly at the centre", "coincident particles", "N = 100,"})
    EXPECT_NE(st.find(c), std::string::npos) << c;
  // The kernel section: every kernel's optimum per shell, and its fixed-count single kernels, where a fixed
  // count means exactly N_n others inside each particle's support, so N·N_n pairs whatever the kernel.
  EXPECT_NE(slurp(file("out") / "report.md").find("## Kernels"), std::string::npos);
  std::istringstream kernels(slurp(file("out") / "kernels.csv"));
  std::string line;
  std::getline(kernels, line);
  EXPECT_EQ(line, "kernel,kind,shell_or_neighbours,min_er_median,neighbour_pct_median,median_s,pairs,er_median");
  std::map<std::string, int> optimumRows, costRows;
  while (std::getline(kernels, line)) {
    std::vector<std::string> f;
    std::stringstream ss(line);
    for (std::string cell; std::getline(ss, cell, ',');) f.push_back(cell);
    ASSERT_GE(f.size(), 7U) << line;
    if (f[1] == "optimum") {
      ++optimumRows[f[0]];
      const double er = std::stod(f[3]), pct = std::stod(f[4]);
      EXPECT_TRUE(er > 0.0 && er <= 1.0) << line;  // a global minimum is at most E_r = 1 (no neighbour)
      EXPECT_TRUE(pct > 0.0 && pct <= 100.0) << line;
    } else {
      ASSERT_EQ(f[1], "fixed_count") << line;
      ++costRows[f[0]];
      EXPECT_EQ(std::stoull(f[6]), 2000ULL * std::stoull(f[2])) << line;
    }
  }
  for (const KernelKind k : kKernelKinds) {
    EXPECT_EQ(optimumRows[kernelName(k)], 3) << kernelName(k);
    EXPECT_EQ(costRows[kernelName(k)], 4) << kernelName(k);  // N_n = 16, 32, 64, 128 (up to N/10)
  }
}

TEST_F(Cli, ReproduceInterruptedChangesNothingAndASecondRunReplacesTheReport) {
  fs::create_directories(file("out"));
  write("out/report.md", "the previous report\n");
  // Start a full-size run, interrupt it while it works, and check the folder is as it was.
  const std::string cmd = std::string(SPHX_CLI_PATH) + " reproduce --quick --N 20000 --out " + quote(file("out").string());
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    execl("/bin/sh", "sh", "-c", ("exec " + cmd + " >/dev/null 2>&1").c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  kill(pid, SIGINT);
  int status = 0;
  waitpid(pid, &status, 0);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) != 0);
  EXPECT_EQ(slurp(file("out") / "report.md"), "the previous report\n");
  EXPECT_EQ(namesIn(file("out")), std::vector<std::string>{"report.md"});  // no temporary folder left
  // A second, complete run replaces it.
  const CliRun r = sphx("reproduce --quick --N 2000 --seeds 1 --out " + quote(file("out").string()));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(slurp(file("out") / "report.md").find("# sphx reproduce"), std::string::npos);
}

TEST_F(Cli, ReproduceRefusesAnUnwritableFolder) {
  write("plain-file", "x");
  const CliRun a = sphx("reproduce --quick --out " + quote(file("plain-file").string()));
  EXPECT_EQ(a.code, 1);
  EXPECT_NE(a.err.find("cannot write to"), std::string::npos) << a.err;
  const CliRun b = sphx("reproduce --quick --out /proc/sphx-no");
  EXPECT_EQ(b.code, 1);
  EXPECT_NE(b.err.find("cannot write to /proc/sphx-no"), std::string::npos) << b.err;
}

}  // namespace
}  // namespace sphx::cli
