#include "computer.hpp"

#include <QPromise>
#include <QtConcurrent/QtConcurrentRun>
#include <omp.h>

#include <chrono>
#include <string_view>

#include "sphx/cost.hpp"
#include "sphx/progress.hpp"

namespace sphx::gui {

namespace {

void compute(QPromise<Outcome>& promise, Computer* computer, std::shared_ptr<scenes::Workbench> bench,
             quint64 serial, scenes::Preset preset, std::uint64_t memoryLimit) {
  Outcome out;
  out.serial = serial;
  out.preset = preset;
  const auto t0 = std::chrono::steady_clock::now();
  auto tracked = t0;  // the tracker's clock starts with the plan, after the estimate
  const auto elapsed = [&tracked] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - tracked).count();
  };
  try {
    ProgressTracker tracker;
    scenes::Control control;
    control.cancelled = [&promise] { return promise.isCanceled(); };
    promise.setProgressRange(0, 1000);
    control.progress = [&](std::string_view stage, double fraction) {
      tracker.update(stage, fraction, elapsed());
      promise.setProgressValue(static_cast<int>(1000.0 * tracker.fraction()));
    };
    control.started = [&](const scenes::WorkEstimate& e) {
      tracker = ProgressTracker(e.plan);
      tracked = std::chrono::steady_clock::now();
      if (e.seconds > kLongWorkSeconds) emit computer->estimated(serial, QString::fromStdString(e.text));
    };
    control.memoryLimit = [memoryLimit] {
      return memoryLimit > 0 ? MemoryLimit{memoryLimit, "--memory-limit"} : availableMemory(omp_get_max_threads());
    };
    const auto scene = scenes::makeScene(preset.scene);
    out.rendered = scenes::runScene(*scene, preset.params, *bench, preset.title, control);
  } catch (const scenes::Cancelled&) {
    return;  // no result: the watcher reports the cancel
  } catch (const MemoryRefused& e) {
    out.error = QString::fromStdString(e.what()) +
                QObject::tr(". Choose fewer particles (N), fewer probes per shell or fewer h values.");
  } catch (const std::bad_alloc&) {
    out.error = QObject::tr("out of memory: an allocation failed. Choose fewer particles (N), fewer probes per "
                            "shell or fewer h values.");
  } catch (const std::exception& e) {
    out.error = QString::fromStdString(e.what());
  }
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  out.counts = bench->counts();
  promise.addResult(std::move(out));
}

}  // namespace

Computer::Computer(QObject* parent) : QObject(parent), m_bench(std::make_shared<scenes::Workbench>()) {
  m_pool.setMaxThreadCount(1);
  m_pool.setExpiryTimeout(-1);
  connect(&m_watcher, &QFutureWatcher<Outcome>::finished, this, &Computer::onFinished);
  connect(&m_watcher, &QFutureWatcher<Outcome>::progressValueChanged, this,
          [this](int v) { emit progressChanged(v, m_watcher.progressMaximum()); });
}

Computer::~Computer() {
  m_pending.reset();
  m_watcher.cancel();
  m_watcher.waitForFinished();
}

quint64 Computer::request(const scenes::Preset& preset) {
  m_pending = std::make_pair(++m_serial, preset);
  if (m_running) {
    m_watcher.cancel();  // stale: stop at the next stage boundary, then start the newest
  } else {
    startNext();
  }
  return m_serial;
}

void Computer::cancel() {
  if (m_pending) {
    const quint64 s = m_pending->first;
    m_pending.reset();
    if (!m_running) emit cancelled(s);
  }
  if (m_running) m_watcher.cancel();
}

void Computer::startNext() {
  if (!m_pending) return;
  auto [serial, preset] = std::move(*m_pending);
  m_pending.reset();
  m_running = true;
  m_runningSerial = serial;
  emit started(serial);
  m_watcher.setFuture(QtConcurrent::run(&m_pool, compute, this, m_bench, serial, std::move(preset), m_memoryLimit));
}

void Computer::onFinished() {
  m_running = false;
  const QFuture<Outcome> f = m_watcher.future();
  if (f.resultCount() > 0) {
    const Outcome out = f.result();
    if (out.error.isEmpty()) {
      emit resultReady(out);
    } else {
      emit failed(out.serial, out.error);
    }
  } else {
    emit cancelled(m_runningSerial);
  }
  startNext();
}

}  // namespace sphx::gui
