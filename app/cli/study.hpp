#pragma once
// sphx study's tasks as the command and its report share them (cmd_study.cpp runs them over the ranks;
// study_report.cpp assembles results.csv, summary.csv, the report and scaling.png from their files).
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace sphx::cli {

struct StudyConfig {
  std::vector<std::size_t> n;
  std::vector<std::uint64_t> seeds;
  std::vector<double> rc, gamma;
  std::vector<std::string> kernel{"m4"};
  std::size_t perShell = 30;
  std::size_t hValues = 200;
  std::string window = "0:100";
  std::string emodChoice = "nearest-er";
  std::string method = "er-optimal";  // which optimum the scaling figure follows: er-optimal or emod-optimal
};

struct Task {
  std::size_t index = 0;
  std::size_t n = 0;
  std::uint64_t seed = 1;
  double rc = 0.25, gamma = 5.0 / 3.0;
  std::string kernel = "m4";
};

// The task columns of results.csv and summary.csv, a task's cells, and its checkpoint file in DIR.
std::string taskColumns();
std::string taskCells(const Task& t);
std::filesystem::path taskFile(const std::filesystem::path& dir, const Task& t);

// Reads every task's checkpoint in task order and writes DIR/results.csv, summary.csv, report.md,
// report.html and scaling.png, each whole or not at all. `seconds`: this run's compute time, for the
// report. Throws OutputError for a missing or malformed task file.
void assembleStudy(const StudyConfig& c, const std::vector<Task>& tasks, const std::filesystem::path& dir,
                   double seconds);

}  // namespace sphx::cli
