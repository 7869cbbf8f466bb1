#pragma once
// Runs scenes off the GUI thread. One computation at a time on one Workbench (so a change of γ or k
// reuses every cached stage); requests coalesce: the latest parameters win, a running computation is
// asked to cancel (checked between stages) and the newest request starts when it stops.
#include <QElapsedTimer>
#include <QFutureWatcher>
#include <QObject>
#include <QThreadPool>
#include <cstdint>
#include <memory>
#include <optional>

#include "presets.hpp"
#include "scene.hpp"

namespace sphx::gui {

struct Outcome {
  quint64 serial = 0;
  scenes::Preset preset;
  scenes::Rendered rendered;
  scenes::WorkCounts counts;
  double seconds = 0.0;
  QString error;  // a refused parameter set: the message, and nothing else
};

class Computer : public QObject {
  Q_OBJECT
 public:
  explicit Computer(QObject* parent = nullptr);
  ~Computer() override;  // cancels and waits for a running computation

  // Returns the serial of this request; results carry the serial they were made for.
  quint64 request(const scenes::Preset& preset);
  void cancel();  // the running computation and any pending request
  bool busy() const { return m_running; }
  // Refuse work whose estimated memory exceeds this many bytes (0: the memory this process may still
  // take, sphx::availableMemory).
  void setMemoryLimit(std::uint64_t bytes) { m_memoryLimit = bytes; }
  quint64 latestSerial() const { return m_serial; }

 signals:
  void started(quint64 serial);
  void progressChanged(int done, int total);
  // Emitted from the worker as lasting work starts: its estimate ("… about 12 s and 1.6 GB").
  void estimated(quint64 serial, const QString& text);
  void resultReady(const sphx::gui::Outcome& outcome);
  void failed(quint64 serial, const QString& message);
  void cancelled(quint64 serial);

 private:
  void startNext();
  void onFinished();
  std::shared_ptr<scenes::Workbench> m_bench;
  // One long-lived worker thread: OpenMP keeps one team for it instead of a new team (and spinning
  // idle threads) for every pool thread a task happens to land on.
  QThreadPool m_pool;
  QFutureWatcher<Outcome> m_watcher;
  std::optional<std::pair<quint64, scenes::Preset>> m_pending;
  quint64 m_serial = 0;
  quint64 m_runningSerial = 0;
  bool m_running = false;
  std::uint64_t m_memoryLimit = 0;
};

}  // namespace sphx::gui
