// sphx study: a grid of (N, seed, r_c, γ, kernel) tasks, each a sample, a sweep and its optima; on this
// machine, or spread over the ranks of an MPI launch (mpirun -np K sphx study …). Each finished task is
// checkpointed atomically in DIR/tasks/, and results.csv, summary.csv, the report and scaling.png are
// assembled from those files in task order, so they are the same bytes for any K and after --resume.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <numeric>
#include <set>
#include <sstream>

#include "atomic_output.hpp"
#include "mpi_session.hpp"
#include "commands.hpp"
#include "csv.hpp"
#include "optima_csv.hpp"
#include "options.hpp"
#include "progress.hpp"
#include "study.hpp"
#include "sphx/study.hpp"

namespace sphx::cli {

namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

[[noreturn]] void bad(const std::string& file, const std::string& key, const std::string& what) {
  throw UsageError(file + ": '" + key + "' " + what);
}

// A number or a list of numbers; gamma and r_c may be fractions written as strings ("5/3").
std::vector<double> reals(const json& v, const std::string& file, const std::string& key) {
  std::vector<double> out;
  for (const json& e : v.is_array() ? v : json::array({v})) {
    double x = 0.0;
    if (e.is_number()) x = e.get<double>();
    else if (e.is_string()) {
      try {
        x = parseReal(e.get<std::string>());
      } catch (const UsageError&) {
        bad(file, key, "holds '" + e.get<std::string>() + "', not a number");
      }
    } else bad(file, key, "must be a number, a fraction \"5/3\" or a list of them");
    if (!(x > 0.0) || !std::isfinite(x)) bad(file, key, "values must be finite and > 0");
    out.push_back(x);
  }
  if (out.empty()) bad(file, key, "is an empty list");
  return out;
}

std::vector<std::uint64_t> wholes(const json& v, const std::string& file, const std::string& key, std::uint64_t lo,
                                  std::uint64_t hi) {
  std::vector<std::uint64_t> out;
  for (const json& e : v.is_array() ? v : json::array({v})) {
    if (!e.is_number_integer() || e.get<long long>() < static_cast<long long>(lo) ||
        e.get<unsigned long long>() > hi)
      bad(file, key, "must hold whole numbers in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
    out.push_back(e.get<std::uint64_t>());
  }
  if (out.empty()) bad(file, key, "is an empty list");
  return out;
}

StudyConfig readConfig(const std::string& file) {
  std::ifstream in(file);
  if (!in) throw InputError(file + ": cannot be read");
  json j;
  try {
    j = json::parse(in);
  } catch (const json::parse_error& e) {
    throw InputError(file + ": not JSON (" + e.what() + ")");
  }
  if (!j.is_object()) throw UsageError(file + ": the config must be a JSON object");
  StudyConfig c;
  for (const char* required : {"N", "seeds", "rc", "gamma"})
    if (!j.contains(required)) bad(file, required, "is missing (the grid needs N, seeds, rc and gamma)");
  for (const auto& [key, v] : j.items()) {
    if (key == "N") {
      for (const std::uint64_t x : wholes(v, file, key, 3, 100000000)) c.n.push_back(x);
    } else if (key == "seeds") {
      // A count k means the seeds 1 … k; a list names them.
      if (v.is_number_integer()) {
        const std::uint64_t k = wholes(v, file, key, 1, 100000).front();
        for (std::uint64_t s = 1; s <= k; ++s) c.seeds.push_back(s);
      } else {
        c.seeds = wholes(v, file, key, 0, UINT64_MAX);
      }
    } else if (key == "rc") c.rc = reals(v, file, key);
    else if (key == "gamma") c.gamma = reals(v, file, key);
    else if (key == "kernel") {
      c.kernel.clear();
      for (const json& e : v.is_array() ? v : json::array({v})) {
        if (!e.is_string()) bad(file, key, "must name kernels among: " + kernelNames());
        try {
          c.kernel.push_back(kernelName(parseKernel(e.get<std::string>())));
        } catch (const std::invalid_argument&) {
          bad(file, key, "must name kernels among: " + kernelNames() + ", not " + e.dump());
        }
      }
      if (c.kernel.empty()) bad(file, key, "is an empty list");
    } else if (key == "probes_per_shell") c.perShell = wholes(v, file, key, 1, 100000).front();
    else if (key == "h_values") c.hValues = wholes(v, file, key, 2, 100000).front();
    else if (key == "nn_window") {
      if (!v.is_string()) bad(file, key, "must be a string \"LO:HI\" (% of N)");
      c.window = v.get<std::string>();
      optimumOptions(c.window, c.emodChoice);  // UsageError for a bad window
    } else if (key == "method") {
      if (v != "er-optimal" && v != "emod-optimal") bad(file, key, "must be \"er-optimal\" or \"emod-optimal\"");
      c.method = v.get<std::string>();
    } else {
      bad(file, key, "is not a study key (N, seeds, rc, gamma, kernel, probes_per_shell, h_values, nn_window, method)");
    }
  }
  for (const std::size_t n : c.n)
    if (c.perShell > n) bad(file, "probes_per_shell", "is more than the " + std::to_string(n) + " particles of a task");
  return c;
}

std::vector<Task> tasksOf(const StudyConfig& c) {
  std::vector<Task> out;
  for (const std::size_t n : c.n)
    for (const double rc : c.rc)
      for (const double g : c.gamma)
        for (const std::string& k : c.kernel)
          for (const std::uint64_t s : c.seeds) out.push_back({out.size(), n, s, rc, g, k});
  return out;
}

// The normalised config: a resumed run must be the same study.
std::string configText(const StudyConfig& c) {
  json j = {{"N", c.n},           {"seeds", c.seeds},         {"rc", c.rc},     {"gamma", c.gamma},
            {"kernel", c.kernel}, {"probes_per_shell", c.perShell}, {"h_values", c.hValues},
            {"nn_window", c.window}, {"method", c.method}};
  return j.dump(2) + "\n";
}

StudyParams studyParamsOf(const StudyConfig& c, const Task& t) {
  StudyParams p;
  p.n = t.n;
  p.seed = t.seed;
  p.rc = t.rc;
  p.gamma = t.gamma;
  p.kernel = parseKernel(t.kernel);
  p.hValues = c.hValues;
  p.probes = ShellProbes{c.perShell};
  p.optimum = optimumOptions(c.window, c.emodChoice);
  return p;
}

// One task: sample, sweep, optima; its rows written whole to its checkpoint file.
void runTask(const StudyConfig& c, const Task& t, const fs::path& dir, const RunOptions& run, const WorkControl& control) {
  Study study(studyParamsOf(c, t));
  study.setControl(control);
  study.setMemoryLimit([run] { return run.limit(); });
  AtomicOutput out(taskFile(dir, t));
  const auto& optima = study.optima();
  for (std::size_t q = 0; q < optima.size(); ++q) {
    out.stream() << taskCells(t) << ',';
    writeOptimaRow(out.stream(), study, q, KernelColumn::Omit);  // the task's columns name the kernel
    out.stream() << '\n';
  }
  out.commit();
}

// ---- the run ------------------------------------------------------------------------------------------

struct StudyArgs {
  std::string config, out;
  bool resume = false;
  RunOptions run;
};

// Whether any rank failed. A rank with an `error` says why first and then throws ReportedError; a rank without
// one learns of the failure only from the collective, so it cannot exit (which makes mpirun end the job)
// before that message is written. (Rethrown after the collective, the failing rank's message was sometimes
// lost to the others' earlier exit.) False, and nothing said, where no rank failed.
bool failedEverywhere(const MpiSession& mpi, const std::exception_ptr& error) {
  const std::string who = mpi.on() ? "sphx (rank " + std::to_string(mpi.rank()) + ")" : "sphx";
  const int code = error != nullptr ? reportError(error, who) : 0;
  if (!mpi.anyFailed(error != nullptr)) return false;
  if (error != nullptr) throw ReportedError(code);
  return true;
}

void runStudy(const StudyArgs& a) {
  const MpiSession mpi;  // MPI only under a launcher (mpirun); a plain `sphx study` never touches it
  const StudyConfig c = readConfig(a.config);  // every rank reads it; a bad config fails before any work
  const std::vector<Task> tasks = tasksOf(c);
  const fs::path dir(a.out);
  const std::string cfg = configText(c);
  std::exception_ptr error;
  if (mpi.rank() == 0) {
    try {
      std::error_code ec;
      fs::create_directories(dir / "tasks", ec);
      if (ec) throw OutputError("cannot create " + (dir / "tasks").string() + ": " + ec.message());
      const fs::path stored = dir / "config.json";
      if (fs::exists(stored)) {
        std::ifstream in(stored);
        std::stringstream ss;
        ss << in.rdbuf();
        if (!a.resume) throw UsageError(a.out + " holds an earlier study: give --resume to finish it, or another --out");
        if (ss.str() != cfg) throw UsageError("--resume: " + a.config + " is not the study in " + stored.string());
      } else {
        AtomicOutput out(stored);
        out.stream() << cfg;
        out.commit();
      }
    } catch (...) {
      error = std::current_exception();
    }
  }
  if (failedEverywhere(mpi, error)) throw OutputError("rank 0 could not prepare " + a.out);
  // My share: every K-th task not already checkpointed.
  std::vector<Task> mine;
  for (const Task& t : tasks)
    if (static_cast<int>(t.index % static_cast<std::size_t>(mpi.size())) == mpi.rank() && !fs::is_regular_file(taskFile(dir, t)))
      mine.push_back(t);
  ProgressMeter meter(mpi.on() ? "sphx study (rank " + std::to_string(mpi.rank()) + ")" : std::string("sphx study"),
                      a.run.quiet);
  std::vector<PlannedStage> plan;
  for (const Task& t : mine) {
    // The core's estimate of the task's sweep (sphx/cost.hpp: from its planned grid, in O(N) memory; the
    // sample is drawn again when the task runs, which costs little beside the sweep).
    Study planned(studyParamsOf(c, t));
    plan.push_back({"task " + std::to_string(t.index), planned.cost().seconds()});
  }
  meter.plan(plan);
  meter.note(std::to_string(mine.size()) + " of " + std::to_string(tasks.size()) + " tasks to run here" +
             (tasks.size() - mine.size() > 0 && mpi.size() == 1 ? " (the others are done)" : ""));
  const auto t0 = std::chrono::steady_clock::now();
  try {
    for (const Task& t : mine) {
      const ProgressSink sink = meter.sink();
      const std::string stage = "task " + std::to_string(t.index);
      runTask(c, t, dir, a.run, WorkControl{{}, [&](std::string_view, double f) {
                                              if (sink) sink(stage, f);
                                            }});
      if (sink) sink(stage, 1.0);
    }
  } catch (...) {
    error = std::current_exception();
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (failedEverywhere(mpi, error))
    throw OutputError("another rank's task failed; the tasks finished so far are kept in " + (dir / "tasks").string() +
                      " (--resume finishes them)");
  meter.finish();
  if (mpi.rank() == 0) assembleStudy(c, tasks, dir, seconds);
  if (mpi.rank() == 0 && !a.run.quiet)
    std::cerr << "sphx study: " << (dir / "results.csv").string() << ", summary.csv, report.md, report.html, scaling.png\n";
}

}  // namespace

std::string taskColumns() { return "task,N,seed,rc,gamma,kernel"; }
std::string taskCells(const Task& t) {
  return std::to_string(t.index) + ',' + std::to_string(t.n) + ',' + std::to_string(t.seed) + ',' + formatNumber(t.rc) +
         ',' + formatNumber(t.gamma) + ',' + t.kernel;
}
std::filesystem::path taskFile(const std::filesystem::path& dir, const Task& t) {
  char name[32];
  std::snprintf(name, sizeof name, "task-%06zu.csv", t.index);
  return dir / "tasks" / name;
}


void addStudyCommand(CLI::App& app) {
  auto args = std::make_shared<StudyArgs>();
  CLI::App* cmd = app.add_subcommand(
      "study", "a grid of (N, seed, r_c, gamma) sweeps and how the optimal h scales with N; on this machine or over "
               "the ranks of mpirun -np K");
  cmd->add_option("--config", args->config,
                  "JSON grid: N, seeds (a count or a list), rc, gamma (numbers, fractions \"5/3\" or lists), "
                  "kernel, probes_per_shell, h_values, nn_window, method (er-optimal or emod-optimal)")
      ->required();
  cmd->add_option("--out", args->out, "output directory: results.csv, summary.csv, report.md/html, scaling.png")
      ->required();
  cmd->add_flag("--resume", args->resume, "finish an interrupted study in --out (its checkpointed tasks are kept)");
  addRunOptions(*cmd, args->run);
  cmd->callback([args] { runStudy(*args); });
}

}  // namespace sphx::cli
