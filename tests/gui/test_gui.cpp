// Qt Test GUI tests of sphx-gui (label "gui", run under Xvfb): sliders change the model and the numbers
// shown in the expected direction, cancelling works, a saved session reopens to the same view, bad
// sessions are refused in the window, and the view's framebuffer matches `sphx render`.
#include <QApplication>
#include <QComboBox>
#include <QDoubleSpinBox>
#include <QSignalSpy>
#include <QStandardPaths>
#include <QTemporaryDir>
#include <QtTest>
#include <cmath>

#include "computer.hpp"
#include "image.hpp"
#include <QJsonDocument>
#include <QJsonObject>

#include "latency.hpp"
#include "main_window.hpp"
#include "param_panel.hpp"
#include "probe_panel.hpp"
#include "render.hpp"
#include "sphx/plummer.hpp"
#include "vtk_view.hpp"

using namespace sphx;

namespace {

scenes::Preset small(const std::string& scene = "overlay") {
  scenes::Preset p;
  p.scene = scene;
  p.params.n = 3000;
  p.params.perShell = 10;
  p.params.hValues = 60;
  return p;
}

scenes::Image toImage(const QImage& in) {
  const QImage img = in.convertToFormat(QImage::Format_RGB888);
  scenes::Image out;
  out.width = img.width();
  out.height = img.height();
  out.rgb.resize(3 * static_cast<std::size_t>(out.width) * static_cast<std::size_t>(out.height));
  for (int y = 0; y < img.height(); ++y)
    std::memcpy(out.rgb.data() + 3 * static_cast<std::size_t>(y) * out.width, img.constScanLine(y),
                3 * static_cast<std::size_t>(out.width));
  return out;
}

// The table column named `name` of the shown outcome.
std::vector<double> column(const gui::MainWindow& w, const std::string& name) {
  const auto& t = w.shown()->rendered.table;
  const auto it = std::find(t.columns.begin(), t.columns.end(), name);
  std::vector<double> v;
  for (const auto& row : t.values) v.push_back(row[static_cast<std::size_t>(it - t.columns.begin())]);
  return v;
}

}  // namespace

class GuiTest : public QObject {
  Q_OBJECT
 private slots:
  void initTestCase() { QStandardPaths::setTestModeEnabled(true); }

  // r_c only scales the sample (one seed): every h_opt scales with it and every error stays.
  void rcSliderScalesEveryOptimalH() {
    gui::MainWindow w(small());
    w.show();
    QVERIFY(gui::waitForView(w, 60000));
    const auto h0 = column(w, "h"), e0 = column(w, "e_r");
    w.params()->rc()->setValue(0.3);
    QVERIFY(gui::waitForView(w, 60000));
    QCOMPARE(w.current().params.rc, 0.3);
    QCOMPARE(w.shown()->preset.params.rc, 0.3);
    const auto h1 = column(w, "h"), e1 = column(w, "e_r");
    QCOMPARE(h1.size(), h0.size());
    for (std::size_t i = 0; i < h0.size(); ++i) {
      if (!std::isfinite(h0[i])) continue;
      QVERIFY2(std::abs(h1[i] / h0[i] - 0.3 / 0.25) < 2e-3, qPrintable(QString("probe %1: %2 -> %3").arg(i).arg(h0[i]).arg(h1[i])));
      QVERIFY(std::abs(e1[i] - e0[i]) < 1e-2 * std::max(e0[i], 1e-3) + 1e-6);
    }
  }

  // The latency report moves every slider on the window's figure and then on the 3-D view, one JSON line
  // each, and leaves the 3-D scene shown.
  void latencyReportCoversTheFigureAndTheThreeDView() {
    gui::MainWindow w(small());
    w.show();
    const QStringList lines = gui::runLatencyReport(w, 1);
    QCOMPARE(lines.size(), 10);
    // The kernel selector first, at the figure's own N: to wendland-c6 and back.
    const QJsonObject k = QJsonDocument::fromJson(lines[0].toUtf8()).object();
    QCOMPARE(k["slider"].toString(), QString("kernel"));
    QCOMPARE(k["view"].toString(), QString("overlay"));
    QCOMPARE(k["from"].toString(), QString("m4"));
    QCOMPARE(k["to"].toString(), QString("wendland-c6"));
    QCOMPARE(k["N"].toDouble(), 3000.0);
    QCOMPARE(k["moves"].toInt(), 2);
    QVERIFY(k["median_ms"].toDouble() > 0.0);
    QVERIFY(k["to_median_ms"].toDouble() > 0.0 && k["back_median_ms"].toDouble() > 0.0);
    QVERIFY(k["first_to_ms"].toDouble() > 0.0);
    QCOMPARE(w.current().params.kernel, KernelKind::M4);
    const QStringList sliders = {"gamma", "h_ratio", "rc", "N"};
    for (int i = 0; i < 8; ++i) {
      const QJsonObject o = QJsonDocument::fromJson(lines[i + 1].toUtf8()).object();
      QCOMPARE(o["slider"].toString(), sliders[i % 4]);
      QCOMPARE(o["view"].toString(), QString(i < 4 ? "overlay" : "particles-3d"));
      QCOMPARE(o["moves"].toInt(), 1);
      QVERIFY(o["median_ms"].toDouble() > 0.0);
    }
    QCOMPARE(w.current().scene, std::string("particles-3d"));
  }

  // γ changes the exact field as K γ ρ^(γ−2) |∇ρ|: the shown moduli follow, and no density is redone.
  void gammaSliderChangesTheExactFieldAsThePolytropeSays() {
    gui::MainWindow w(small());
    w.show();
    QVERIFY(gui::waitForView(w, 60000));
    const auto e0 = column(w, "exact_modulus");
    const auto r = column(w, "r_over_rc");
    const int densities = w.shown()->counts.stages.densities;
    const double g0 = w.current().params.gamma, g1 = 2.0;
    w.params()->gamma()->setValue(g1);
    QVERIFY(gui::waitForView(w, 60000));
    QCOMPARE(w.shown()->preset.params.gamma, g1);
    QCOMPARE(w.shown()->counts.stages.densities, densities);
    const auto e1 = column(w, "exact_modulus");
    const PlummerModel model(w.current().params.rc);
    for (std::size_t i = 0; i < e0.size(); ++i) {
      if (!(e0[i] > 0)) continue;
      const double rho = model.density(r[i] * w.current().params.rc);
      const double expected = e0[i] * (g1 / g0) * std::pow(rho, g1 - g0);
      QVERIFY2(std::abs(e1[i] - expected) <= 1e-9 * expected, qPrintable(QString::number(i)));
    }
  }

  // k moves h_dir only: h_mod and its N_n stay, no optimum is searched again, E_dir changes.
  void ratioSliderMovesOnlyTheDirectionKernel() {
    scenes::Preset p = small();
    p.params.method = scenes::Method::DoubleKernel;
    gui::MainWindow w(p);
    w.show();
    QVERIFY(gui::waitForView(w, 60000));
    const auto h0 = column(w, "h"), d0 = column(w, "e_dir");
    const int optima = w.shown()->counts.stages.optima;
    w.params()->ratio()->setValue(3.0);
    QVERIFY(gui::waitForView(w, 60000));
    QCOMPARE(w.shown()->preset.params.ratio, 3.0);
    QCOMPARE(w.shown()->counts.stages.optima, optima);
    QVERIFY(column(w, "h") == h0);
    QVERIFY(column(w, "e_dir") != d0);
  }

  // The window of neighbour counts beside the method: the optima move into it, the curves are kept when the
  // window ends before they do, and the probe's readout gives its global optimum too.
  void neighbourWindowTakesTheOptimaInsideIt() {
    gui::MainWindow w(small());
    w.show();
    QVERIFY(gui::waitForView(w, 60000));
    w.params()->windowHi()->setValue(2.0);
    QVERIFY(gui::waitForView(w, 60000));
    QCOMPARE(w.shown()->preset.params.window.hi, 2.0);
    const auto& r = w.shown()->rendered;
    QVERIFY(!r.probes.empty());
    int outside = 0;
    for (const auto& probe : r.probes) {
      QVERIFY2(100.0 * probe.nNgb / 3000.0 <= 2.0 + 1e-9, "an optimum outside the window");
      QVERIFY(probe.global.errors.eR <= probe.errors.eR);
      outside += (probe.optimumFlags & kOptimumOutsideWindow) != 0U;
    }
    QVERIFY2(outside > 0, "with N_n ≤ 2 % of N some global optima lie outside");
    w.selectProbe(0);
    QVERIFY(w.probePanel()->numbersText().contains("global E_r optimum"));
  }

  // N resamples: more particles, and each probe's N_n at h_opt is a count out of the new N.
  void nSliderResamples() {
    gui::MainWindow w(small());
    w.show();
    QVERIFY(gui::waitForView(w, 60000));
    const int samples = w.shown()->counts.stages.particles;
    w.params()->n()->setValue(4000);
    QVERIFY(gui::waitForView(w, 60000));
    QCOMPARE(w.shown()->preset.params.n, std::size_t{4000});
    QCOMPARE(w.shown()->counts.stages.particles, samples + 1);
    for (const double nn : column(w, "n_ngb")) QVERIFY(nn < 4000);
    QVERIFY(w.statusText().contains("last computation"));
  }

  // The kernel selector beside the method: the view is recomputed with that kernel (its footnote says so,
  // the optima move), the sample is kept, and a session keeps the kernel.
  void kernelSelectorRecomputesWithTheKernelAndKeepsTheSample() {
    QTemporaryDir dir;
    gui::MainWindow w(small());
    w.show();
    QVERIFY(gui::waitForView(w, 60000));
    const int samples = w.shown()->counts.stages.particles, densities = w.shown()->counts.stages.densities;
    const auto h0 = column(w, "h");
    QComboBox* kernel = w.params()->kernel();
    QCOMPARE(kernel->count(), static_cast<int>(kKernelKinds.size()));
    QCOMPARE(kernel->currentData().toString(), QString("m4"));
    kernel->setCurrentIndex(kernel->findData(QString("m6")));
    QVERIFY(gui::waitForView(w, 60000));
    QCOMPARE(w.shown()->preset.params.kernel, KernelKind::M6);
    QCOMPARE(w.shown()->counts.stages.particles, samples);
    QCOMPARE(w.shown()->counts.stages.densities, densities + 1);
    QVERIFY2(w.shown()->rendered.figure.footnote.find("quintic-spline kernel M6") != std::string::npos,
             w.shown()->rendered.figure.footnote.c_str());
    QVERIFY(column(w, "h") != h0);
    const QString path = dir.filePath("k.json");
    QVERIFY(w.saveSession(path));
    kernel->setCurrentIndex(kernel->findData(QString("m4")));
    QVERIFY(gui::waitForView(w, 60000));
    QCOMPARE(w.current().params.kernel, KernelKind::M4);
    QVERIFY(column(w, "h") == h0);
    QVERIFY(w.openSession(path));
    QVERIFY(gui::waitForView(w, 60000));
    QCOMPARE(w.current().params.kernel, KernelKind::M6);
    QCOMPARE(kernel->currentData().toString(), QString("m6"));
  }

  // A kernel the parameters do not allow (the η rule below the kernel's lowest η) is refused inline, and
  // the view keeps the kernel it has.
  void aKernelThatCannotApplyIsRefusedInline() {
    scenes::Preset p = small();
    p.params.method = scenes::Method::EtaRule;
    p.params.eta = 0.8;  // above M4's π^(-1/3) = 0.683, below Wendland C6's (1365/(512π))^(1/3) = 0.947
    gui::MainWindow w(p);
    w.show();
    QVERIFY(gui::waitForView(w, 60000));
    QVERIFY(w.message().isEmpty());
    QComboBox* kernel = w.params()->kernel();
    kernel->setCurrentIndex(kernel->findData(QString("wendland-c6")));
    QVERIFY2(w.message().contains("wendland-c6") && w.message().contains("eta"), qPrintable(w.message()));
    QCOMPARE(w.current().params.kernel, KernelKind::M4);
    kernel->setCurrentIndex(kernel->findData(QString("m5")));  // M5's lowest η is 0.611: accepted
    QVERIFY(gui::waitForView(w, 60000));
    QVERIFY(w.message().isEmpty());
    QCOMPARE(w.shown()->preset.params.kernel, KernelKind::M5);
  }

  void cancellingStopsALongComputation() {
    gui::MainWindow w(small());
    w.show();
    QVERIFY(gui::waitForView(w, 60000));
    const quint64 shownBefore = w.shown()->serial;
    QSignalSpy cancelled(w.computer(), &gui::Computer::cancelled);
    w.params()->n()->setValue(200000);  // a sweep of minutes at this size
    QTest::qWait(1500);                  // well inside the long stages
    QElapsedTimer t;
    t.start();
    w.computer()->cancel();
    QVERIFY(cancelled.wait(60000) || cancelled.count() > 0);
    QVERIFY2(t.elapsed() < 5000, qPrintable(QString("the cancel took %1 ms").arg(t.elapsed())));
    QVERIFY(!w.computer()->busy());
    QCOMPARE(w.shown()->serial, shownBefore);  // the old view stays
  }

  // A long computation announces its estimate in the status bar as it starts.
  void aLongComputationShowsItsEstimate() {
    gui::MainWindow w(small());
    w.show();
    QVERIFY(gui::waitForView(w, 60000));
    w.params()->n()->setValue(200000);  // estimated at minutes
    QTRY_VERIFY_WITH_TIMEOUT(w.statusBarText().contains("N = 200000"), 20000);
    QVERIFY2(w.statusBarText().contains(" GB"), qPrintable(w.statusBarText()));
    QVERIFY(w.statusBarText().contains("about"));
    w.computer()->cancel();
    QTRY_VERIFY_WITH_TIMEOUT(!w.computer()->busy(), 60000);
  }

  // N whose sweep would not fit is refused inline before anything large is allocated; the view stays.
  void aSampleThatCannotFitIsRefusedAndTheViewKept() {
    gui::MainWindow w(small(), 100'000'000);  // 100 MB: N = 3000 fits (about 20 MB), N = 50000 does not
    w.show();
    QVERIFY(gui::waitForView(w, 60000));
    const quint64 shownBefore = w.shown()->serial;
    QElapsedTimer t;
    t.start();
    w.params()->n()->setValue(50000);
    QTRY_VERIFY_WITH_TIMEOUT(!w.message().isEmpty(), 30000);
    QVERIFY2(w.message().contains("needs about") && w.message().contains("--memory-limit"),
             qPrintable(w.message()));
    QVERIFY2(t.elapsed() < 5000, qPrintable(QString("the refusal took %1 ms").arg(t.elapsed())));
    QTRY_VERIFY_WITH_TIMEOUT(!w.computer()->busy(), 10000);
    QCOMPARE(w.shown()->serial, shownBefore);
    QCOMPARE(w.shown()->preset.params.n, std::size_t{3000});
  }

  void savedSessionReopensToTheSameView() {
    QTemporaryDir dir;
    gui::MainWindow w(small("shell-stats"));
    w.resize(1200, 700);
    w.show();
    QVERIFY(gui::waitForView(w, 60000));
    QTest::qWait(50);
    const QImage before = w.view()->grabFramebuffer();
    const QString path = dir.filePath("s.json");
    QVERIFY(w.saveSession(path));
    w.params()->gamma()->setValue(1.4);
    QVERIFY(gui::waitForView(w, 60000));
    QVERIFY(w.openSession(path));
    QVERIFY(gui::waitForView(w, 60000));
    QCOMPARE(w.current().params.gamma, 5.0 / 3.0);
    QCOMPARE(w.current().scene, std::string("shell-stats"));
    QTest::qWait(50);
    const QImage after = w.view()->grabFramebuffer();
    const auto d = scenes::compareImages(toImage(before), toImage(after), 0);
    QVERIFY(d.sameSize);
    QCOMPARE(d.differing, std::size_t{0});
  }

  void badSessionsAreRefusedInTheWindowAndTheStateIsKept() {
    QTemporaryDir dir;
    gui::MainWindow w(small());
    w.show();
    QVERIFY(gui::waitForView(w, 60000));
    const scenes::SceneParams kept = w.current().params;
    const auto write = [&](const char* name, const QByteArray& text) {
      QFile f(dir.filePath(name));
      f.open(QIODevice::WriteOnly);
      f.write(text);
      return dir.filePath(name);
    };
    QVERIFY(!w.openSession(write("a.json", R"({"scene": "overlay", "params": {"gamma": -2}})")));
    QVERIFY(w.message().contains("gamma"));
    QVERIFY(!w.openSession(write("b.json", R"({"params": {}})")));
    QVERIFY(w.message().contains("missing 'scene'"));
    QVERIFY(!w.openSession(dir.filePath("none.json")));
    QVERIFY(w.message().contains("none.json"));
    QCOMPARE(w.current().params.gamma, kept.gamma);
    QCOMPARE(w.current().params.n, kept.n);
  }

  // Presentation mode shows the paper's caption and enlarges the figure's fonts; dark mode darkens the
  // VTK figure too, while Export PNG keeps the publication style unless asked (issue 15).
  void presentationAndDarkModesRestyleTheFigureButNotTheExport() {
    QTemporaryDir dir;
    scenes::Preset p = scenes::loadPreset("fig3");
    p.params.n = 3000;
    p.params.perShell = 10;
    p.params.hValues = 60;
    gui::MainWindow w(p);
    w.show();
    QVERIFY(gui::waitForView(w, 60000));
    QVERIFY(w.caption().isEmpty());
    w.setPresentationMode(true);
    QVERIFY(w.caption().contains("three different radial zones"));
    QCOMPARE(w.view()->style().fontScale, 1.3);
    w.setDark(true, false);
    QVERIFY(w.view()->style().dark);
    QTest::qWait(200);
    const QImage frame = w.view()->grabFramebuffer();
    QVERIFY(!frame.isNull());
    QVERIFY2(qGray(frame.pixel(4, 4)) < 80, "the dark figure's ground is dark");
    QVERIFY(w.exportPng(dir.filePath("light.png")));
    QImage light(dir.filePath("light.png"));
    QCOMPARE(qGray(light.pixel(4, 4)), 255);  // the publication style
    w.setExportInViewStyle(true);
    QVERIFY(w.exportPng(dir.filePath("dark.png")));
    QVERIFY(qGray(QImage(dir.filePath("dark.png")).pixel(4, 4)) < 80);
    w.setDark(false, false);
    w.setPresentationMode(false);
    QVERIFY(w.caption().isEmpty());
    QCOMPARE(w.view()->style().fontScale, 1.0);
  }

  void hoveringAVectorShowsItsProbe() {
    gui::MainWindow w(small());
    w.show();
    QVERIFY(gui::waitForView(w, 60000));
    const auto& r = w.shown()->rendered;
    QVERIFY(!r.probes.empty());
    w.selectProbe(3);
    const auto& p = r.probes[3];
    QVERIFY(w.probePanel()->numbersText().contains(QString("particle %1").arg(p.id)));
    QCOMPARE(scenes::nearestProbe(r, r.anchors[3].panel, r.anchors[3].x + 0.2, 0.5), r.anchors[3].probe);
    // A real mouse move over the view's surface: across the first panel until a vector is under it.
    QWindow* surface = w.view()->surface();
    QSignalSpy hovered(w.view(), &gui::VtkView::hovered);
    std::size_t shownProbe = scenes::kNoProbe;
    for (int i = 1; i < 40 && shownProbe == scenes::kNoProbe; ++i) {
      QTest::mouseMove(surface, QPoint(surface->width() * i / 40, surface->height() / 6));
      QCoreApplication::processEvents();
      if (hovered.isEmpty()) continue;
      shownProbe = scenes::nearestProbe(r, hovered.last()[0].toInt(), hovered.last()[1].toDouble(), 0.5);
    }
    QVERIFY2(!hovered.isEmpty(), "no mouse move over the view reached a panel");
    QVERIFY2(shownProbe != scenes::kNoProbe, "no vector under the mouse across the first panel");
    QVERIFY(w.probePanel()->numbersText().contains(QString("particle %1").arg(r.probes[shownProbe].id)));
  }

  // kernel-comparison's panel (c) shows the probe selected (hovered or clicked) and the view draws it; the
  // scene and a return to the overlay compute nothing the workbench has (one study per kernel kept).
  void kernelComparisonFollowsTheProbeAndAReturnRecomputesNothing() {
    scenes::Preset p = small();
    p.params.costInPairs = true;
    gui::MainWindow w(p);
    w.show();
    QVERIFY(gui::waitForView(w, 60000));
    const StageCounts overlay = w.shown()->counts.stages;
    QVERIFY(w.chooseScene("kernel-comparison"));
    QVERIFY(gui::waitForView(w, 120000));
    QCOMPARE(w.shown()->preset.scene, std::string("kernel-comparison"));
    QCOMPARE(w.shown()->counts.stages.particles, overlay.particles);
    QCOMPARE(w.shown()->counts.stages.neighbourhoods, overlay.neighbourhoods);
    qInfo("kernel-comparison at N = %zu: %.0f ms", p.params.n, 1e3 * w.shown()->seconds);
    const auto title = [&] { return w.shown()->rendered.figure.panels.at(2).title; };
    const auto& probes = w.shown()->rendered.probes;
    QVERIFY2(title().find("probe " + std::to_string(probes.at(0).id)) != std::string::npos, title().c_str());
    const QImage before = w.view()->grabFramebuffer();
    const std::size_t q = probes.size() - 1;  // the outer shell's last
    w.selectProbe(q);
    QVERIFY2(title().find("probe " + std::to_string(probes[q].id)) != std::string::npos, title().c_str());
    const QImage after = w.view()->grabFramebuffer();
    QVERIFY(after != before);
    const qreal dpr = w.view()->devicePixelRatioF();
    const scenes::Image offscreen = scenes::renderFigure(w.shown()->rendered.figure,
                                                         static_cast<int>(w.view()->width() * dpr),
                                                         static_cast<int>(w.view()->height() * dpr));
    const auto d = scenes::compareImages(offscreen, toImage(after), 48);
    QVERIFY2(d.sameSize && d.fraction() <= 0.002, qPrintable(QString("%1 of %2 pixels differ").arg(d.differing).arg(d.total)));
    const scenes::WorkCounts all = w.shown()->counts;
    QVERIFY(w.chooseScene("overlay"));
    QVERIFY(gui::waitForView(w, 60000));
    qInfo("back to the overlay: %.0f ms", 1e3 * w.shown()->seconds);
    QCOMPARE(w.shown()->counts.stages.densities, all.stages.densities);
    QCOMPARE(w.shown()->counts.stages.optima, all.stages.optima);
    QCOMPARE(w.shown()->counts.wholeFieldRuns, all.wholeFieldRuns);
  }

  // Export PNG draws through the renderer of `sphx render`; Export CSV writes the table behind the view.
  void exportsWriteTheRendererPixelsAndTheTable() {
    QTemporaryDir dir;
    gui::MainWindow w(small("shell-stats"));
    w.show();
    QVERIFY(gui::waitForView(w, 60000));
    const QString png = dir.filePath("v.png"), csv = dir.filePath("v.csv");
    QVERIFY(w.exportPng(png, 800, 500));
    const scenes::Image written = scenes::readPng(png.toStdString());
    const scenes::Image direct = scenes::renderFigure(w.shown()->rendered.figure, 800, 500);
    QCOMPARE(scenes::compareImages(direct, written, 0).differing, std::size_t{0});
    QVERIFY(w.exportCsv(csv));
    QFile f(csv);
    QVERIFY(f.open(QIODevice::ReadOnly));
    const QList<QByteArray> lines = f.readAll().split('\n');
    QCOMPARE(lines.front(), QByteArray("shell,index,id,r_over_rc,h,e_r,e_mod,e_dir,cos_theta,n_ngb_percent"));
    QCOMPARE(lines.size() - 2, static_cast<int>(w.shown()->rendered.table.values.size()));  // header, rows, final ''
    // An unwritable path is refused in the window, and nothing is left behind.
    QVERIFY(!w.exportCsv("/nonexistent-dir/v.csv"));
    QVERIFY(w.message().contains("/nonexistent-dir/v.csv"));
  }

  // A slider step paints one frame: the selected probe, re-asserted after every frame, must not paint an
  // unchanged picture again (that second frame once delayed the next result by 10–20 ms), in a 2-D figure
  // and in the 3-D view with its halo.
  void aSliderStepPaintsOneFrame() {
    for (const std::string scene : {"overlay", "particles-3d"}) {
      gui::MainWindow w(small(scene));
      w.show();
      QVERIFY(gui::waitForView(w, 60000));
      QTest::qWait(300);  // whatever the first frame set off
      QSignalSpy painted(w.view(), &gui::VtkView::framePainted);
      w.params()->ratio()->setValue(w.params()->ratio()->value() * 1.1);
      QVERIFY(gui::waitForView(w, 60000));
      QTest::qWait(300);
      QVERIFY2(painted.count() == 1, qPrintable(QString("%1: %2 frames for one step").arg(scene.c_str()).arg(painted.count())));
    }
  }

  // The main view's frame is the off-screen render of `sphx render`, pixel for pixel within tolerance.
  void viewFramebufferMatchesTheOffscreenRender() {
    scenes::Workbench bench;
    const scenes::Preset p = small("double-kernel");
    const auto rendered = scenes::runScene(*scenes::makeScene(p.scene), p.params, bench);
    gui::VtkView view;
    view.setFixedSize(900, 600);
    view.setFigure(rendered.figure);
    QSignalSpy painted(&view, &gui::VtkView::framePainted);
    view.show();
    QVERIFY(painted.wait(10000) || painted.count() > 0);
    const QImage grab = view.grabFramebuffer();
    // In device pixels: at a device-pixel ratio of 2 (QT_SCALE_FACTOR=2) the view is a 1800×1200 render.
    const qreal dpr = view.devicePixelRatioF();
    const auto w = static_cast<int>(900 * dpr), h = static_cast<int>(600 * dpr);
    const scenes::Image offscreen = scenes::renderFigure(rendered.figure, w, h);
    const scenes::Image shown = toImage(grab);
    std::size_t ink = 0;  // not a blank frame: lines and text are drawn
    for (std::size_t i = 0; i < shown.rgb.size(); i += 3) ink += shown.rgb[i] < 128 || shown.rgb[i + 2] < 128;
    QVERIFY(ink > shown.rgb.size() / 3 / 100);
    const auto d = scenes::compareImages(offscreen, shown, 48);
    qInfo("framebuffer against off-screen render: %zu of %zu pixels differ (largest channel difference %d)",
          d.differing, d.total, d.maxChannelDiff);
    QVERIFY(d.sameSize);
    QVERIFY2(d.fraction() <= 0.002, qPrintable(QString("%1 of %2 pixels differ").arg(d.differing).arg(d.total)));
    // And what the window system shows, read back from the screen, is that frame too.
    const scenes::Image onScreen = toImage(view.presentedFrame());
    const auto s = scenes::compareImages(offscreen, onScreen, 48);
    qInfo("on screen against off-screen render: %zu of %zu pixels differ", s.differing, s.total);
    QVERIFY(s.sameSize);
    QVERIFY2(s.fraction() <= 0.002, qPrintable(QString("%1 of %2 pixels differ on screen").arg(s.differing).arg(s.total)));
  }
};

int main(int argc, char** argv) {
  gui::prepareQtForVtk();
  QApplication app(argc, argv);
  QApplication::setOrganizationName("sphx-tests");
  GuiTest t;
  return QTest::qExec(&t, argc, argv);
}

#include "test_gui.moc"
