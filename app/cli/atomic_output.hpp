#pragma once
// An output file that appears whole or not at all: written to a temporary file beside the target and
// renamed over it on commit(). Until then an existing target is left untouched.
#include <filesystem>
#include <fstream>
#include <stdexcept>

namespace sphx::cli {

struct OutputError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

class AtomicOutput {
 public:
  // Creates the temporary file now, so an unwritable path fails before any work is done.
  // Throws OutputError naming the path and the reason.
  explicit AtomicOutput(std::filesystem::path target);
  ~AtomicOutput();  // removes the temporary file unless committed
  AtomicOutput(const AtomicOutput&) = delete;
  AtomicOutput& operator=(const AtomicOutput&) = delete;

  std::ostream& stream() { return m_out; }
  const std::filesystem::path& target() const { return m_target; }
  // Flushes, checks every write succeeded, and renames onto the target. Throws OutputError.
  void commit();

 private:
  std::filesystem::path m_target;
  std::filesystem::path m_temp;
  std::ofstream m_out;
  bool m_committed = false;
};

}  // namespace sphx::cli
