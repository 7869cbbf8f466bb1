#pragma once
// A test fixture that runs the real sphx binary in a fresh temporary folder and captures its exit
// code, stdout and stderr.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace sphx::cli {

namespace fs = std::filesystem;

struct CliRun {
  int code;
  std::string out;
  std::string err;
};

inline std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

inline std::string quote(const std::string& s) {
  std::string q = "'";
  for (const char c : s) q += (c == '\'') ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

class Cli : public ::testing::Test {
 protected:
  void SetUp() override {
    m_dir = fs::temp_directory_path() /
            ("sphx_cli_" + std::to_string(::getpid()) + "_" +
             ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(m_dir);
    fs::create_directories(m_dir);
  }
  void TearDown() override { fs::remove_all(m_dir); }

  // withoutDisplay runs it with DISPLAY unset, as on a machine with no screen.
  CliRun sphx(const std::string& args, bool withoutDisplay = false) const {
    return sphxUnder(withoutDisplay ? "env -u DISPLAY" : "", args);
  }
  // Run under a wrapper command ("prlimit --as=…", "env -u DISPLAY"). The captured streams live outside
  // the test's folder, so listing() shows only what sphx wrote.
  CliRun sphxUnder(const std::string& wrapper, const std::string& args) const {
    const fs::path out = fs::path(m_dir.string() + ".stdout");
    const fs::path err = fs::path(m_dir.string() + ".stderr");
    const std::string cmd = wrapper + (wrapper.empty() ? "" : " ") + SPHX_CLI_PATH + " " + args + " >" +
                            quote(out.string()) + " 2>" + quote(err.string()) + " </dev/null";
    const int status = std::system(cmd.c_str());
    CliRun r{WIFEXITED(status) ? WEXITSTATUS(status) : -1, slurp(out), slurp(err)};
    fs::remove(out);
    fs::remove(err);
    return r;
  }
  fs::path file(const std::string& name) const { return m_dir / name; }
  fs::path write(const std::string& name, const std::string& text) const {
    std::ofstream(file(name), std::ios::binary) << text;
    return file(name);
  }
  std::vector<std::string> listing() const {
    std::vector<std::string> names;
    for (const auto& e : fs::directory_iterator(m_dir)) names.push_back(e.path().filename().string());
    std::sort(names.begin(), names.end());
    return names;
  }

  fs::path m_dir;
};

}  // namespace sphx::cli
