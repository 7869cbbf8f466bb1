#include "latency.hpp"

#include <QComboBox>
#include <QElapsedTimer>
#include <QEventLoop>
#include <QJsonArray>
#include <QJsonDocument>
#include <QJsonObject>
#include <QTimer>
#include <algorithm>
#include <functional>
#include <vector>

#include "main_window.hpp"
#include "param_panel.hpp"

namespace sphx::gui {

bool waitForView(MainWindow& window, int timeoutMs) {
  const quint64 want = window.computer()->latestSerial();
  if (window.shown() && window.shown()->serial >= want && !window.computer()->busy()) return true;
  QEventLoop loop;
  bool ok = false;
  const auto c1 = QObject::connect(&window, &MainWindow::viewUpdated, &loop, [&](quint64 s) {
    if (s >= window.computer()->latestSerial()) {
      ok = true;
      loop.quit();
    }
  });
  const auto c2 = QObject::connect(window.computer(), &Computer::failed, &loop, [&] { loop.quit(); });
  QTimer::singleShot(timeoutMs, &loop, &QEventLoop::quit);
  loop.exec();
  QObject::disconnect(c1);
  QObject::disconnect(c2);
  return ok;
}

QStringList runLatencyReport(MainWindow& window, int moves) {
  QStringList lines;
  // The longest gap between ticks of a 5 ms timer: how long the event loop was ever blocked.
  QElapsedTimer sinceTick;
  qint64 worstGap = 0, sliderGap = 0;
  QTimer ticker;
  ticker.setInterval(5);
  QObject::connect(&ticker, &QTimer::timeout, [&] {
    const qint64 gap = sinceTick.restart();
    worstGap = std::max(worstGap, gap);
    sliderGap = std::max(sliderGap, gap);
  });
  const auto medianOf = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v.empty() ? -1.0 : v[v.size() / 2];
  };
  // `count` changes made by move(i), each timed from the change to the frame that shows its result (kept
  // in `times` if given).
  const auto measure = [&](const QString& name, const QString& view, int count, const std::function<void(int)>& move,
                           std::vector<double>* times = nullptr) {
    std::vector<double> ms, compute;
    sliderGap = 0;
    for (int i = 0; i < count; ++i) {
      QElapsedTimer t;
      t.start();
      move(i);
      if (!waitForView(window, 60000)) break;
      ms.push_back(static_cast<double>(t.nsecsElapsed()) / 1e6);
      compute.push_back(1000.0 * window.shown()->seconds);
    }
    if (times != nullptr) *times = ms;
    std::vector<double> sorted = ms;
    std::sort(sorted.begin(), sorted.end());
    return QJsonObject{{"slider", name},
                       {"view", view},
                       {"median_ms", medianOf(ms)},
                       {"min_ms", sorted.empty() ? -1.0 : sorted.front()},
                       {"max_ms", sorted.empty() ? -1.0 : sorted.back()},
                       {"compute_median_ms", medianOf(compute)},
                       {"event_loop_max_gap_ms", static_cast<double>(sliderGap)},
                       {"moves", static_cast<int>(ms.size())}};
  };
  const auto line = [&lines](const QJsonObject& o) {
    lines << QString::fromUtf8(QJsonDocument(o).toJson(QJsonDocument::Compact));
  };
  struct Slider {
    const char* name;
    SliderSpin* widget;
    double a, b;  // the values it moves between
  };
  ParamPanel* p = window.params();
  const auto slidersNow = [p] {
    const double g = p->gamma()->value(), k = p->ratio()->value(), rc = p->rc()->value(), n = p->n()->value();
    return std::vector<Slider>{{"gamma", p->gamma(), g, g * 1.12},
                               {"h_ratio", p->ratio(), k, k * 1.26},
                               {"rc", p->rc(), rc, rc * 1.2},
                               {"N", p->n(), n, std::round(n * 1.07)}};
  };
  waitForView(window, 120000);
  sinceTick.start();
  ticker.start();
  // The kernel selector first, while N is still the figure's own: the shown kernel → wendland-c6 and back,
  // `moves` times (every switch recomputes the densities and what follows: a Study keeps one kernel's).
  {
    QComboBox* kernel = p->kernel();
    const int from = kernel->currentIndex();
    int to = kernel->findData(QString::fromStdString(kernelName(KernelKind::WendlandC6)));
    if (to == from) to = kernel->findData(QString::fromStdString(kernelName(KernelKind::M4)));
    std::vector<double> ms, there, back;
    QJsonObject o = measure(
        "kernel", QString::fromStdString(window.current().scene), 2 * moves,
        [&](int i) { kernel->setCurrentIndex(i % 2 == 0 ? to : from); }, &ms);
    for (std::size_t i = 0; i < ms.size(); ++i) (i % 2 == 0 ? there : back).push_back(ms[i]);
    o["from"] = kernel->itemData(from).toString();
    o["to"] = kernel->itemData(to).toString();
    o["to_median_ms"] = medianOf(there);
    o["back_median_ms"] = medianOf(back);
    // The first switch computes the new kernel's densities and what follows; later ones may find both
    // kernels' studies kept by the workbench, so the first is reported on its own.
    o["first_to_ms"] = there.empty() ? -1.0 : there.front();
    o["N"] = static_cast<double>(window.current().params.n);
    line(o);
  }
  // The window's own figure, then the same sliders on the 3-D view (from where the first pass left them,
  // each move again to a new value).
  std::vector<std::pair<QString, std::vector<Slider>>> passes{{QString::fromStdString(window.current().scene), slidersNow()}};
  for (std::size_t pass = 0; pass < 2; ++pass) {
    if (pass == 1) {
      if (window.current().scene == "particles-3d" || !window.chooseScene("particles-3d")) break;
      waitForView(window, 120000);
      passes.emplace_back("particles-3d", slidersNow());
    }
    for (const Slider& s : passes[pass].second)
      // A new value every move: nothing may come from a cache of an earlier value.
      line(measure(s.name, passes[pass].first, moves,
                   [&](int i) { s.widget->setValue(s.a + (s.b - s.a) * (i + 1) / moves); }));
  }
  ticker.stop();
  line(QJsonObject{{"event_loop_max_gap_ms", static_cast<double>(worstGap)}});
  return lines;
}

}  // namespace sphx::gui
