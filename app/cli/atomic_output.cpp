#include "atomic_output.hpp"

#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <string>
#include <system_error>

namespace sphx::cli {

namespace {
std::atomic<unsigned> g_counter{0};
}

AtomicOutput::AtomicOutput(std::filesystem::path target) : m_target(std::move(target)) {
  const std::string name = m_target.string();
  std::error_code ec;
  if (m_target.empty()) throw OutputError("the output path is empty");
  if (std::filesystem::is_directory(m_target, ec)) throw OutputError("cannot write " + name + ": it is a directory");
  const std::filesystem::path dir = m_target.has_parent_path() ? m_target.parent_path() : ".";
  if (!std::filesystem::is_directory(dir, ec))
    throw OutputError("cannot write " + name + ": the folder " + dir.string() + " does not exist");
  // Appended piece by piece: GCC 12's -Wrestrict misfires on "." + std::string (its bug 105329).
  std::string temp = ".";
  temp += m_target.filename().string();
  temp += ".tmp." + std::to_string(::getpid()) + "." + std::to_string(g_counter++);
  m_temp = dir / temp;
  errno = 0;
  m_out.open(m_temp, std::ios::binary | std::ios::trunc);
  if (!m_out) {
    const int err = errno;
    throw OutputError("cannot write " + name + ": " + (err != 0 ? std::strerror(err) : "cannot create a file there"));
  }
}

AtomicOutput::~AtomicOutput() {
  if (!m_committed) {
    m_out.close();
    std::error_code ec;
    std::filesystem::remove(m_temp, ec);
  }
}

void AtomicOutput::commit() {
  m_out.flush();
  const bool ok = static_cast<bool>(m_out);
  m_out.close();
  if (!ok || m_out.fail()) throw OutputError("cannot write " + m_target.string() + ": a write failed (disk full?)");
  std::error_code ec;
  std::filesystem::rename(m_temp, m_target, ec);
  if (ec) throw OutputError("cannot write " + m_target.string() + ": " + ec.message());
  m_committed = true;
}

}  // namespace sphx::cli
