// The sphx binary end to end: good runs give the library's numbers; every bad input gives one clear
// line on stderr, exit code 1 or 2, and leaves the output path untouched.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "cli_fixture.hpp"
#include "csv.hpp"
#include "sphx/errors.hpp"
#include "sphx/estimators.hpp"
#include "sphx/sampler.hpp"
#include "sphx/study.hpp"

namespace sphx::cli {
namespace {

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, sep)) out.push_back(item);
  return out;
}

TEST_F(Cli, SampleWritesTheSamplersParticles) {
  const CliRun r = sphx("sample --N 300 --rc 0.5 --seed 9 --out " + file("p.csv").string());
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string text = slurp(file("p.csv"));
  EXPECT_EQ(text.substr(0, 6), "x,y,z\n");
  EXPECT_EQ(readParticlesCsv(file("p.csv")), samplePlummer(PlummerModel(0.5), 300, 9));  // 17 digits: exact
}

TEST_F(Cli, FieldWritesOneRowPerProbeWithTheLibrarysNumbers) {
  ASSERT_EQ(sphx("sample --N 400 --rc 0.25 --seed 3 --out " + file("p.csv").string()).code, 0);
  const CliRun r = sphx("field --particles " + file("p.csv").string() +
                     " --rc 0.25 --gamma 5/3 --h 0.08 --probes 7,0,399 --out " + file("f.csv").string());
  ASSERT_EQ(r.code, 0) << r.err;
  const auto lines = split(slurp(file("f.csv")), '\n');
  ASSERT_EQ(lines.size(), 4U);
  const auto header = split(lines[0], ',');
  for (const char* col : {"id", "n_ngb", "rho", "gx", "gy", "gz", "ex", "ey", "ez", "E_r", "E_mod", "E_dir", "flags"})
    EXPECT_NE(std::find(header.begin(), header.end(), col), header.end()) << col;
  const auto column = [&header](const char* name) {
    return static_cast<std::size_t>(std::find(header.begin(), header.end(), name) - header.begin());
  };

  const ParticleSet ps = ParticleSet::equalMass(samplePlummer(PlummerModel(0.25), 400, 3), 1.0);
  const IdList probes = {7, 0, 399};
  const FieldEstimate f = sphPressureField(ps, Polytrope{5.0 / 3.0}, UniformH{0.08}, probes);
  for (std::size_t k = 0; k < probes.size(); ++k) {
    const auto row = split(lines[k + 1], ',');
    ASSERT_EQ(row.size(), header.size());
    EXPECT_EQ(std::stoul(row[column("id")]), probes[k]);
    EXPECT_EQ(std::stoul(row[column("n_ngb")]), f.neighbours[k]);
    EXPECT_EQ(std::stod(row[column("rho")]), f.rho[k]);
    EXPECT_EQ(std::stod(row[column("gx")]), f.field(0, static_cast<Eigen::Index>(k)));
    EXPECT_EQ(std::stod(row[column("gz")]), f.field(2, static_cast<Eigen::Index>(k)));
    const Vec3 e = exactPressureField(PlummerModel(0.25), Polytrope{5.0 / 3.0}, ps.positions().col(probes[k]));
    EXPECT_EQ(std::stod(row[column("ey")]), e.y());
    EXPECT_EQ(std::stod(row[column("E_r")]), decomposeError(e, f.field.col(static_cast<Eigen::Index>(k))).eR);
    EXPECT_EQ(row[column("flags")], "ok");
  }
}

// --eta: each particle's h from the η rule; the numbers are the library's, and ρ h³ = m η³ at every row.
TEST_F(Cli, FieldTakesTheEtaRule) {
  ASSERT_EQ(sphx("sample --N 500 --rc 0.25 --seed 4 --out " + file("p.csv").string()).code, 0);
  const CliRun r = sphx("field --particles " + file("p.csv").string() + " --rc 0.25 --gamma 5/3 --eta 1.3 --out " +
                        file("f.csv").string());
  ASSERT_EQ(r.code, 0) << r.err;
  const auto lines = split(slurp(file("f.csv")), '\n');
  ASSERT_EQ(lines.size(), 501U);
  const auto header = split(lines[0], ',');
  const auto column = [&header](const char* name) {
    return static_cast<std::size_t>(std::find(header.begin(), header.end(), name) - header.begin());
  };
  const ParticleSet ps = ParticleSet::equalMass(samplePlummer(PlummerModel(0.25), 500, 4), 1.0);
  const FieldEstimate f = sphPressureField(ps, Polytrope{5.0 / 3.0}, EtaRule{1.3}, allParticles(500));
  for (std::size_t k = 0; k < 500; ++k) {
    const auto row = split(lines[k + 1], ',');
    const double h = std::stod(row[column("h")]), rho = std::stod(row[column("rho")]);
    EXPECT_EQ(h, f.h[k]);
    EXPECT_EQ(std::stod(row[column("gx")]), f.field(0, static_cast<Eigen::Index>(k)));
    EXPECT_NEAR(rho * h * h * h, 1.3 * 1.3 * 1.3 / 500.0, 1e-12 * 1.3 * 1.3 * 1.3 / 500.0);
  }
}

// --kernel: each kernel's numbers are the library's, the fixed count is counted inside the kernel's own
// support (2.5h for m5), and an unknown name exits 2 listing the kernels.
TEST_F(Cli, FieldTakesEveryKernel) {
  ASSERT_EQ(sphx("sample --N 300 --rc 0.25 --seed 5 --out " + file("p.csv").string()).code, 0);
  const ParticleSet ps = ParticleSet::equalMass(samplePlummer(PlummerModel(0.25), 300, 5), 1.0);
  for (const KernelKind k : kKernelKinds) {
    const CliRun r = sphx("field --particles " + file("p.csv").string() + " --rc 0.25 --gamma 5/3 --neighbours 20 " +
                          "--kernel " + kernelName(k) + " --out " + file("f.csv").string());
    ASSERT_EQ(r.code, 0) << r.err;
    const auto lines = split(slurp(file("f.csv")), '\n');
    ASSERT_EQ(lines.size(), 301U);
    const auto header = split(lines[0], ',');
    const auto column = [&header](const char* name) {
      return static_cast<std::size_t>(std::find(header.begin(), header.end(), name) - header.begin());
    };
    const FieldEstimate f = sphPressureField(ps, Polytrope{5.0 / 3.0}, FixedNeighbours{20}, allParticles(300), k);
    for (std::size_t i = 0; i < 300; i += 37) {
      const auto row = split(lines[i + 1], ',');
      EXPECT_EQ(std::stoul(row[column("n_ngb")]), 20U) << kernelName(k);
      EXPECT_EQ(std::stod(row[column("h")]), f.h[i]) << kernelName(k);
      EXPECT_EQ(std::stod(row[column("rho")]), f.rho[i]) << kernelName(k);
      EXPECT_EQ(std::stod(row[column("gy")]), f.field(1, static_cast<Eigen::Index>(i))) << kernelName(k);
    }
  }
  const CliRun bad = sphx("field --particles " + file("p.csv").string() +
                          " --rc 0.25 --gamma 5/3 --h 0.1 --kernel gaussian --out " + file("g.csv").string());
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.err.find("unknown kernel 'gaussian'; the kernels are m4, m5, m6, wendland-c2, wendland-c4, wendland-c6"),
            std::string::npos)
      << bad.err;
  EXPECT_FALSE(fs::exists(file("g.csv")));
}

TEST_F(Cli, FieldWithoutProbesCoversEveryParticleAndFlagsTheUndefined) {
  write("p.csv", "x,y,z,label\n0,0,0,centre\n0.1,0,0,a\n5,5,5,far\n");
  const CliRun r = sphx("field --particles " + file("p.csv").string() + " --rc 0.25 --gamma 1.4 --h 0.2 --out " +
                     file("f.csv").string());
  ASSERT_EQ(r.code, 0) << r.err;
  const auto lines = split(slurp(file("f.csv")), '\n');
  ASSERT_EQ(lines.size(), 4U);
  EXPECT_NE(lines[1].find(",nan,"), std::string::npos);
  EXPECT_NE(lines[1].find("exact_zero"), std::string::npos);  // at the centre
  EXPECT_NE(lines[3].find("zero_estimate"), std::string::npos);  // no neighbours
  EXPECT_EQ(lines[1].substr(0, 2), "0,");
  EXPECT_EQ(lines[3].substr(0, 2), "2,");
}

TEST_F(Cli, EverySubcommandHasHelp) {
  for (const char* sub : {"sample", "field", "summary"}) {
    const CliRun r = sphx(std::string(sub) + " --help");
    EXPECT_EQ(r.code, 0) << sub;
    EXPECT_NE(r.out.find("--"), std::string::npos) << sub;
  }
  EXPECT_EQ(sphx("--help").code, 0);
}

struct BadCase {
  const char* name;
  std::string args;   // {P} is a good particle file, {D} the test folder, {O} the output path
  const char* says;   // a piece of the one-line message
};

TEST_F(Cli, BadInputIsRefusedCleanly) {
  write("good.csv", "x,y,z\n0,0,0.1\n0.1,0,0\n0,0.2,0\n0.3,0.1,0\n");
  write("empty.csv", "");
  write("header.csv", "x,y,z\n");
  write("nocol.csv", "x,y\n1,2\n");
  write("text.csv", "x,y,z\n1,2,3\n1,two,3\n");
  write("inf.csv", "x,y,z\n1,2,inf\n");
  write("ragged.csv", "x,y,z\n1,2,3\n4,5\n");
  fs::create_directory(file("adir.csv"));
  const std::vector<BadCase> cases = {
      {"missing file", "field --particles {D}/none.csv --rc 1 --gamma 2 --h 1 --out {O}", "no such file"},
      {"unreadable (a folder)", "field --particles {D}/adir.csv --rc 1 --gamma 2 --h 1 --out {O}", "is a directory"},
      {"empty file", "field --particles {D}/empty.csv --rc 1 --gamma 2 --h 1 --out {O}", "empty"},
      {"header only", "field --particles {D}/header.csv --rc 1 --gamma 2 --h 1 --out {O}", "no particles"},
      {"missing column", "field --particles {D}/nocol.csv --rc 1 --gamma 2 --h 1 --out {O}", "nocol.csv:1:"},
      {"non-numeric", "field --particles {D}/text.csv --rc 1 --gamma 2 --h 1 --out {O}", "text.csv:3:"},
      {"non-finite", "field --particles {D}/inf.csv --rc 1 --gamma 2 --h 1 --out {O}", "inf.csv:2:"},
      {"ragged row", "field --particles {D}/ragged.csv --rc 1 --gamma 2 --h 1 --out {O}", "ragged.csv:3:"},
      {"N = 0", "sample --N 0 --rc 1 --out {O}", "--N"},
      {"N < 0", "sample --N -5 --rc 1 --out {O}", "--N"},
      {"N not a number", "sample --N many --rc 1 --out {O}", "--N"},
      {"rc = 0", "sample --N 10 --rc 0 --out {O}", "--rc"},
      {"rc < 0", "field --particles {P} --rc -1 --gamma 2 --h 1 --out {O}", "--rc"},
      {"h = 0", "field --particles {P} --rc 1 --gamma 2 --h 0 --out {O}", "--h"},
      {"h < 0", "field --particles {P} --rc 1 --gamma 2 --h -0.1 --out {O}", "--h"},
      {"gamma = 0", "field --particles {P} --rc 1 --gamma 0 --h 1 --out {O}", "--gamma"},
      {"gamma < 0", "field --particles {P} --rc 1 --gamma -5/3 --h 1 --out {O}", "--gamma"},
      {"gamma not finite", "field --particles {P} --rc 1 --gamma inf --h 1 --out {O}", "--gamma"},
      {"probe out of range", "field --particles {P} --rc 1 --gamma 2 --h 1 --probes 0,4 --out {O}", "out of range"},
      {"probe malformed", "field --particles {P} --rc 1 --gamma 2 --h 1 --probes 0,x --out {O}", "--probes"},
      {"too many neighbours", "field --particles {P} --rc 1 --gamma 2 --neighbours 3 --out {O}", "neighbour"},
      {"no h at all", "field --particles {P} --rc 1 --gamma 2 --out {O}", "--h"},
      {"eta too small", "field --particles {P} --rc 1 --gamma 2 --eta 0.6 --out {O}", "eta"},
      {"eta and h", "field --particles {P} --rc 1 --gamma 2 --eta 1.2 --h 1 --out {O}", "--eta"},
      {"unknown option", "field --particles {P} --rc 1 --gamma 2 --h 1 --colour red --out {O}", "--colour"},
      {"unknown subcommand", "plot --out {O}", "plot"},
      {"missing --out", "sample --N 10 --rc 1", "--out"},
      {"output folder missing", "sample --N 10 --rc 1 --out {D}/no/such/dir/x.csv", "does not exist"},
      {"output is a folder", "sample --N 10 --rc 1 --out {D}/adir.csv", "is a directory"},
  };
  const fs::path out = file("out.csv");
  for (const BadCase& c : cases) {
    write("out.csv", "sentinel\n");
    const auto before = listing();
    std::string args = c.args;
    for (const auto& [key, value] :
         {std::pair<std::string, std::string>{"{P}", file("good.csv").string()}, {"{D}", m_dir.string()},
          {"{O}", out.string()}}) {
      for (std::size_t pos; (pos = args.find(key)) != std::string::npos;) args.replace(pos, key.size(), value);
    }
    const CliRun r = sphx(args);
    EXPECT_TRUE(r.code == 1 || r.code == 2) << c.name << ": exit " << r.code;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << c.name << ": " << r.err;
    EXPECT_NE(r.err.find(c.says), std::string::npos) << c.name << ": " << r.err;
    EXPECT_EQ(slurp(out), "sentinel\n") << c.name << ": the existing output was touched";
    EXPECT_EQ(listing(), before) << c.name << ": a file was left behind";
  }
}

// An output that cannot be created (a folder without write permission; root bypasses permissions, so
// a path under a regular file is used) fails before any work and writes nothing.
TEST_F(Cli, UnwritableOutputFailsCleanly) {
  write("plain", "not a folder\n");
  const CliRun r = sphx("sample --N 10 --rc 1 --out " + (file("plain") / "x.csv").string());
  EXPECT_TRUE(r.code == 1 || r.code == 2);
  EXPECT_NE(r.err.find("cannot write"), std::string::npos) << r.err;
  EXPECT_EQ(slurp(file("plain")), "not a folder\n");
}

TEST_F(Cli, SweepWritesCurvesAndOptimaOfTheStudy) {
  ASSERT_EQ(sphx("sample --N 800 --rc 0.25 --seed 5 --out " + file("p.csv").string()).code, 0);
  const CliRun r = sphx("sweep --particles " + file("p.csv").string() +
                        " --rc 0.25 --gamma 1.4 --probes-per-shell 3 --h-values 40 --out " + file("c.csv").string() +
                        " --optima " + file("o.csv").string());
  ASSERT_EQ(r.code, 0) << r.err;
  StudyParams p;
  p.rc = 0.25;
  p.gamma = 1.4;
  p.probes = ShellProbes{3};
  p.hValues = 40;
  Study study(p);
  study.setParticles(readParticlesCsv(file("p.csv")));
  const auto curves = split(slurp(file("c.csv")), '\n');
  EXPECT_EQ(curves[0], "id,shell,h,n_ngb,E_r,E_mod,E_dir,cos_theta,flags");
  std::size_t rows = 0;
  for (const auto& c : study.curves()) rows += c.curve.computed;
  EXPECT_EQ(curves.size(), rows + 1);
  const auto first = split(curves[1], ',');
  EXPECT_EQ(std::stoul(first[0]), study.probes().ids[0]);
  EXPECT_EQ(std::stod(first[2]), study.geometry().grid.h(0));
  const auto optima = split(slurp(file("o.csv")), '\n');
  ASSERT_EQ(optima.size(), 10U);
  const auto o = split(optima[1], ',');
  EXPECT_EQ(std::stod(o[4]), study.optima()[0].byEr.h);
  EXPECT_EQ(std::stod(o[6]), study.optima()[0].byEr.errors.eR);
}

// The window and the crossings end to end: the optima CSV records the window and the choice, the windowed
// optimum has its neighbours inside the window (and is flagged when the global one is not), and the
// crossings file lists the study's crossings.
TEST_F(Cli, SweepTakesAWindowAndWritesEveryCrossing) {
  ASSERT_EQ(sphx("sample --N 800 --rc 0.25 --seed 5 --out " + file("p.csv").string()).code, 0);
  const CliRun r = sphx("sweep --particles " + file("p.csv").string() +
                        " --rc 0.25 --gamma 5/3 --probes-per-shell 3 --nn-window 2:8 --emod-choice smallest-h --out " +
                        file("c.csv").string() + " --optima " + file("o.csv").string() + " --crossings " +
                        file("x.csv").string());
  ASSERT_EQ(r.code, 0) << r.err;
  StudyParams p;
  p.rc = 0.25;
  p.gamma = 5.0 / 3.0;
  p.probes = ShellProbes{3};
  p.optimum.window = NeighbourWindow{2.0, 8.0};
  p.optimum.modulus = ModulusChoice::SmallestH;
  Study study(p);
  study.setParticles(readParticlesCsv(file("p.csv")));
  const auto optima = split(slurp(file("o.csv")), '\n');
  const auto head = split(optima[0], ',');
  ASSERT_EQ(head.size(), 27U);
  EXPECT_EQ(head[18], "nn_window");
  EXPECT_EQ(head[20], "kernel");
  int outside = 0;
  for (std::size_t q = 0; q < study.optima().size(); ++q) {
    const auto o = split(optima[q + 1], ',');
    const ProbeOptima& po = study.optima()[q];
    EXPECT_EQ(o[18], "2:8");
    EXPECT_EQ(o[19], "smallest-h");
    EXPECT_EQ(o[20], "m4");
    EXPECT_EQ(std::stod(o[4]), po.byEr.h);
    EXPECT_EQ(std::stod(o[21]), po.globalEr.h);
    EXPECT_GE(100.0 * po.byEr.nNgb / 800.0, 2.0 - 1e-9);
    EXPECT_LE(100.0 * po.byEr.nNgb / 800.0, 8.0 + 1e-9);
    const bool flagged = o[10].find("outside_window") != std::string::npos;
    const double pct = 100.0 * po.globalEr.nNgb / 800.0;
    EXPECT_EQ(flagged, pct < 2.0 || pct > 8.0) << o[10] << " global at " << pct << " %";
    outside += flagged;
    EXPECT_LE(po.globalEr.errors.eR, po.byEr.errors.eR);
    EXPECT_EQ(std::stoul(o[26]), po.crossings.size());
  }
  EXPECT_GT(outside, 0) << "some global optima lie outside 2-8 % of N";
  const auto crossings = split(slurp(file("x.csv")), '\n');
  EXPECT_EQ(crossings[0], "id,h,n_ngb,E_r,E_dir");
  std::size_t total = 0;
  for (const ProbeOptima& po : study.optima()) total += po.crossings.size();
  EXPECT_EQ(crossings.size(), total + 1);
  const auto c1 = split(crossings[1], ',');
  EXPECT_EQ(std::stod(c1[1]), study.optima()[0].crossings.at(0).h);
}

TEST_F(Cli, SweepRefusesBadInput) {
  write("p.csv", "x,y,z\n0,0,0.1\n0.1,0,0\n0,0.2,0\n0.3,0.1,0\n");
  write("out.csv", "sentinel\n");
  const std::string base = "sweep --particles " + file("p.csv").string() + " --rc 0.25 --gamma 2 --out " + file("out.csv").string();
  for (const auto& [extra, says] : std::vector<std::pair<std::string, std::string>>{
           {" --probes 9", "out of range"}, {" --probes-per-shell 5", "more than"}, {" --h-values 1", "--h-values"},
           {" --probes 1 --probes-per-shell 2", "excludes"}, {" --nn-window 20:10", "0 <= LO < HI <= 100"},
           {" --nn-window 5", "LO:HI"}, {" --nn-window 0:101", "0 <= LO < HI <= 100"},
           {" --emod-choice biggest", "--emod-choice"}}) {
    const CliRun r = sphx(base + extra);
    EXPECT_TRUE(r.code == 1 || r.code == 2) << extra;
    EXPECT_NE(r.err.find(says), std::string::npos) << extra << ": " << r.err;
    EXPECT_EQ(slurp(file("out.csv")), "sentinel\n");
  }
}

// The sweep with another kernel: the optima CSV names it, and E_r at each probe's optimal h is what eq. (3)
// gives there with that kernel (the probe path of the field estimate, not the sweep's tables), and not
// what it gives with M4; the optima differ from M4's on the same sample. Between grid values the sweep
// interpolates P/ρ² (README: within 1e-6 of Σ|terms|; seen up to 1e-5 of E_r with every kernel, M4 too),
// so E_r is held to 1e-4 of itself, and M4 must miss it by far more, 1e-2.
TEST_F(Cli, SweepWithAKernelFindsThatKernelsOptima) {
  ASSERT_EQ(sphx("sample --N 800 --rc 0.25 --seed 5 --out " + file("p.csv").string()).code, 0);
  const auto optimaOf = [&](const std::string& kernel) {
    const CliRun r = sphx("sweep --particles " + file("p.csv").string() +
                          " --rc 0.25 --gamma 5/3 --probes-per-shell 3 --h-values 40 --kernel " + kernel + " --out " +
                          file("c.csv").string() + " --optima " + file(kernel + ".csv").string());
    EXPECT_EQ(r.code, 0) << r.err;
    return split(slurp(file(kernel + ".csv")), '\n');
  };
  const auto m4 = optimaOf("m4");
  const auto c6 = optimaOf("wendland-c6");
  ASSERT_EQ(c6.size(), 10U);
  ASSERT_EQ(m4.size(), c6.size());
  const auto head = split(c6[0], ',');
  const auto col = [&head](const char* name) {
    return static_cast<std::size_t>(std::find(head.begin(), head.end(), name) - head.begin());
  };
  ASSERT_LT(col("kernel"), head.size());
  const ParticleSet ps = ParticleSet::equalMass(readParticlesCsv(file("p.csv")), 1.0);
  const PlummerModel model(0.25);
  const Polytrope eos{5.0 / 3.0};
  int moved = 0, m4Differs = 0;
  for (std::size_t q = 1; q < c6.size(); ++q) {
    const auto row = split(c6[q], ','), rowM4 = split(m4[q], ',');
    EXPECT_EQ(row[col("kernel")], "wendland-c6");
    EXPECT_EQ(rowM4[col("kernel")], "m4");
    ASSERT_EQ(row[col("id")], rowM4[col("id")]);  // the same probes
    const double h = std::stod(row[col("h_Er")]), eR = std::stod(row[col("E_r_at_Er")]);
    moved += h != std::stod(rowM4[col("h_Er")]);
    if (!std::isfinite(eR)) continue;  // the centre: |e| = 0
    const IdList id{static_cast<ParticleId>(std::stoul(row[col("id")]))};
    const Vec3 e = exactPressureField(model, eos, ps.positions().col(id[0]));
    const auto erWith = [&](KernelKind k) {
      return decomposeError(e, sphPressureField(ps, eos, UniformH{h}, id, k).field.col(0)).eR;
    };
    EXPECT_NEAR(erWith(KernelKind::WendlandC6), eR, 1e-4 * std::max(eR, 1e-2)) << "probe " << id[0];
    m4Differs += std::abs(erWith(KernelKind::M4) - eR) > 1e-2 * eR;
  }
  EXPECT_GT(moved, 0) << "wendland-c6 gave M4's optimal h at every probe";
  EXPECT_GT(m4Differs, 0) << "M4 gives the same E_r at wendland-c6's optima";
}

// Every command that takes --kernel refuses an unknown name alike: exit 2, one line, the list of names,
// and nothing written.
TEST_F(Cli, EveryCommandRefusesAnUnknownKernelWithTheNames) {
  ASSERT_EQ(sphx("sample --N 300 --rc 0.25 --out " + file("p.csv").string()).code, 0);
  std::string names;
  for (const KernelKind k : kKernelKinds) names += (names.empty() ? "" : ", ") + kernelName(k);
  const std::string P = file("p.csv").string(), O = file("out").string();
  for (const std::string& args : std::vector<std::string>{
           "field --particles " + P + " --rc 0.25 --gamma 5/3 --h 0.1 --out " + O,
           "sweep --particles " + P + " --rc 0.25 --gamma 5/3 --out " + O,
           "summary --N 1000",
           "render --scene overlay --out " + O + ".png",
           "reproduce --quick --out " + O,
           "bench field --particles " + P + " --gamma 5/3 --h 0.1",
           "bench eta --particles " + P,
           "bench usual --N 1000",
           "bench sweep --particles " + P + " --rc 0.25 --gamma 5/3",
           "bench cost --N 1000"}) {
    const auto before = listing();
    const CliRun r = sphx(args + " --kernel gaussian");
    EXPECT_EQ(r.code, 2) << args;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << args << ": " << r.err;
    EXPECT_NE(r.err.find("unknown kernel 'gaussian'; the kernels are " + names), std::string::npos) << args << ": " << r.err;
    EXPECT_EQ(listing(), before) << args << ": something was written";
  }
}

TEST_F(Cli, BenchPrintsOneJsonObjectLast) {
  ASSERT_EQ(sphx("sample --N 500 --rc 0.25 --out " + file("p.csv").string()).code, 0);
  const CliRun r = sphx("bench field --particles " + file("p.csv").string() + " --gamma 5/3 --h 0.05 --repeat 2");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto lines = split(r.out, '\n');
  const std::string& last = lines.back();
  EXPECT_EQ(last.front(), '{');
  EXPECT_EQ(last.back(), '}');
  for (const char* key : {"\"workload\": \"field\"", "\"n\": 500", "\"pairs\"", "\"threads\"", "\"median_s\"", "\"min_s\""})
    EXPECT_NE(last.find(key), std::string::npos) << key << " in " << last;
}

TEST_F(Cli, SummaryRunsTheDefaultJob) {
  const CliRun r = sphx("summary --N 2000 --neighbours 32");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("N = 2000"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("[0.5, 1.5)"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("32 neighbours within 2h, kernel m4"), std::string::npos) << r.out;
}

// summary --kernel: each particle's h puts the kernel's support midway between its 32nd and 33rd
// neighbours, so with M6 (support 3h) every h is 2/3 of M4's (support 2h) and so is the median.
TEST_F(Cli, SummaryTakesAKernelAndCountsInsideItsSupport) {
  const auto run = [&](const std::string& kernel, std::string& out) {
    const CliRun r = sphx("summary --N 2000 --neighbours 32 --kernel " + kernel);
    EXPECT_EQ(r.code, 0) << r.err;
    out = r.out;
    std::istringstream all(out.substr(out.find("\n  all ") + 1));
    std::string label;
    double particles = 0, nn = 0, h = 0;
    all >> label >> particles >> nn >> h;
    EXPECT_EQ(nn, 32.0) << out;
    return h;
  };
  std::string m4, m6;
  const double h4 = run("m4", m4), h6 = run("m6", m6);
  EXPECT_NE(m6.find("32 neighbours within 3h, kernel m6"), std::string::npos) << m6;
  EXPECT_NEAR(h6 / h4, 2.0 / 3.0, 1e-3) << m4 << m6;  // the table prints 4 digits
}

}  // namespace
}  // namespace sphx::cli

namespace sphx::cli {

// A sweep of seconds says at once what it will cost, then shows its stages with percent and time left
// (plain lines: stderr is a file here), and says when it is done; --quiet prints nothing at all.
TEST_F(Cli, ALongSweepShowsItsEstimateAndProgress) {
  ASSERT_EQ(sphx("sample --N 40000 --rc 0.25 --out " + file("p.csv").string()).code, 0);
  const std::string base = "sweep --particles " + file("p.csv").string() +
                           " --rc 0.25 --gamma 5/3 --probes-per-shell 10 --h-values 100 --out " + file("c.csv").string();
  const CliRun r = sphx(base);
  ASSERT_EQ(r.code, 0) << r.err;
  const auto lines = split(r.err, '\n');
  ASSERT_GE(lines.size(), 3U) << r.err;
  EXPECT_EQ(lines.front().rfind("sphx sweep: estimate N = 40000, 30 probes, ", 0), 0U) << r.err;
  EXPECT_NE(lines.front().find(" MB"), std::string::npos) << r.err;
  EXPECT_NE(lines.front().find("available"), std::string::npos) << r.err;
  bool stageLine = false;
  for (const std::string& l : lines)
    stageLine = stageLine || (l.find(" %") != std::string::npos && l.find("left") != std::string::npos);
  EXPECT_TRUE(stageLine) << r.err;
  EXPECT_EQ(lines.back().rfind("sphx sweep: done in ", 0), 0U) << r.err;
  const std::string curves = slurp(file("c.csv"));
  const CliRun q = sphx(base + " --quiet");
  ASSERT_EQ(q.code, 0) << q.err;
  EXPECT_EQ(q.err, "");
  EXPECT_EQ(slurp(file("c.csv")), curves);  // progress changes no number
}

// Refused before anything large is allocated: exit 2 with the estimate and the limit, in well under
// the time the sweep would take, and no output file, not even a temporary one.
TEST_F(Cli, ASweepThatCannotFitIsRefusedBeforeItAllocates) {
  ASSERT_EQ(sphx("sample --N 100000 --rc 0.25 --out " + file("p.csv").string()).code, 0);
  const std::string base = "sweep --particles " + file("p.csv").string() + " --rc 0.25 --gamma 5/3 --out " +
                           file("c.csv").string() + " --optima " + file("o.csv").string();
  const auto t0 = std::chrono::steady_clock::now();
  const CliRun r = sphx(base + " --memory-limit 500M");
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  // The core's estimate of the sweep the command runs (its cost model is held to the arrays' real sizes
  // in Cost.TheMemoryEstimateIsWhatTheStagesHold): about 1.6 GB here.
  StudyParams sp;
  sp.rc = 0.25;
  sp.gamma = 5.0 / 3.0;
  sp.probes = ShellProbes{30};
  Study study(sp);
  study.setParticles(readParticlesCsv(file("p.csv")));
  const std::string need = formatBytes(study.cost().peakBytes);
  ASSERT_GT(study.cost().peakBytes, 1000000000U);
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("needs about " + need + ", more than the 500 MB available (--memory-limit)"), std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("fewer --h-values"), std::string::npos) << r.err;
  EXPECT_LT(s, 5.0);  // the sweep itself takes about 20 s
  EXPECT_EQ(listing(), std::vector<std::string>{"p.csv"});
  // Under an address-space limit (ulimit -v) the detected limit refuses it the same way.
  const CliRun v = sphxUnder("prlimit --as=1500000000", base);
  EXPECT_EQ(v.code, 2) << v.err;
  EXPECT_NE(v.err.find("address-space limit"), std::string::npos) << v.err;
  EXPECT_EQ(listing(), std::vector<std::string>{"p.csv"});
  // With the estimate overridden, the allocation itself fails: a message and exit 1, not an abort.
  const CliRun a = sphxUnder("prlimit --as=1000000000", base + " --memory-limit 100G");
  EXPECT_EQ(a.code, 1) << a.err;
  EXPECT_NE(a.err.find("out of memory"), std::string::npos) << a.err;
  EXPECT_EQ(listing(), std::vector<std::string>{"p.csv"});
  for (const char* bad : {"lots", "-1G", "0"}) {
    const CliRun b = sphx(base + " --memory-limit " + bad);
    EXPECT_EQ(b.code, 2) << bad;
    EXPECT_NE(b.err.find("--memory-limit"), std::string::npos) << b.err;
  }
}

}  // namespace sphx::cli
