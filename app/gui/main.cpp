// sphx-gui: the desktop explorer.
//   sphx-gui [--preset fig3 | --session FILE.json] [--screenshot FILE.png] [--latency-report]
#include <QApplication>
#include <QCommandLineParser>
#include <QSaveFile>
#include <QTextStream>
#include <QTimer>
#include <cstdio>
#include <string>
#include <vector>

#include "latency.hpp"
#include "main_window.hpp"
#include "presets.hpp"
#include "sphx/cost.hpp"
#include "sphx/field_engine.hpp"
#include "vtk_view.hpp"

int main(int argc, char** argv) {
  // The version needs no display (QApplication would need one first).
  for (int i = 1; i < argc; ++i)
    if (std::string(argv[i]) == "--version" || std::string(argv[i]) == "-v") {
      std::printf("sphx-gui %s (whole-field kernels: %s)\n", SPHX_VERSION, sphx::wholeFieldIsa());
      return 0;
    }
  sphx::gui::prepareQtForVtk();
  // QApplication's constructor takes "-session ID" and "--session ID" out of argv for X11 session
  // management, so --session FILE would never reach the parser: it is read here first.
  QString sessionFile;
  std::vector<char*> args;
  for (int i = 0; i < argc; ++i) {
    const std::string a = argv[i];
    if ((a == "--session" || a == "-session") && i + 1 < argc) {
      sessionFile = QString::fromLocal8Bit(argv[++i]);
    } else if (a.rfind("--session=", 0) == 0) {
      sessionFile = QString::fromLocal8Bit(argv[i] + std::string("--session=").size());
    } else {
      args.push_back(argv[i]);
    }
  }
  int qtArgc = static_cast<int>(args.size());
  args.push_back(nullptr);
  QApplication app(qtArgc, args.data());
  QApplication::setOrganizationName("sphx");
  QApplication::setApplicationName("sphx-gui");
  QApplication::setApplicationVersion(QString("%1 (whole-field kernels: %2)").arg(SPHX_VERSION, sphx::wholeFieldIsa()));
  QCommandLineParser cli;
  cli.setApplicationDescription("sphx explorer: how well SPH approximates the pressure force on a Plummer sphere");
  cli.addHelpOption();
  cli.addVersionOption();
  const QCommandLineOption preset("preset", "Start on a preset (fig1 ... fig13) or a session .json file.", "name", "fig3");
  const QCommandLineOption session("session", "Open a saved session file.", "file");
  const QCommandLineOption shot("screenshot", "Grab the whole window after the first computation, then exit.", "file");
  const QCommandLineOption latency("latency-report", "Switch the kernel and move each slider, print the latency of each as JSON, exit.");
  const QCommandLineOption dark("dark", "Use the dark palette and dark figures for this run.");
  const QCommandLineOption present("presentation", "Start in presentation mode (F11): full screen, large fonts, the caption.");
  const QCommandLineOption memory("memory-limit",
                                  "Refuse work whose estimated memory exceeds this (bytes; k, M, G or KiB, MiB, GiB); "
                                  "default: the memory available.",
                                  "bytes");
  cli.addOptions({preset, session, shot, latency, dark, present, memory});
  cli.process(app);
  std::uint64_t memoryLimit = 0;
  try {
    if (cli.isSet(memory)) memoryLimit = sphx::parseByteSize(cli.value(memory).toStdString());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "sphx-gui: error: --memory-limit: %s\n", e.what());
    return 2;
  }

  sphx::scenes::Preset start;
  try {
    const bool fromSession = !sessionFile.isEmpty();
    start = sphx::scenes::loadPreset((fromSession ? sessionFile : cli.value(preset)).toStdString());
    if (fromSession) start.name.clear();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "sphx-gui: error: %s\n", e.what());
    return 2;
  }
  sphx::gui::MainWindow window(start, memoryLimit);
  if (cli.isSet(dark)) window.setDark(true, false);
  window.show();
  if (cli.isSet(present)) window.setPresentationMode(true);

  if (cli.isSet(shot) || cli.isSet(latency)) {
    int code = 0;
    QTimer::singleShot(0, &window, [&] {
      if (!sphx::gui::waitForView(window, 180000)) {
        std::fprintf(stderr, "sphx-gui: error: the first computation did not finish: %s\n",
                     window.message().toLocal8Bit().constData());
        code = 1;
      } else if (cli.isSet(latency)) {
        for (const QString& line : sphx::gui::runLatencyReport(window)) std::printf("%s\n", line.toUtf8().constData());
      }
      if (code == 0 && cli.isSet(shot)) {
        QApplication::processEvents();
        const QPixmap pix = window.screenshot();
        QSaveFile f(cli.value(shot));
        if (!f.open(QIODevice::WriteOnly) || !pix.save(&f, "PNG") || !f.commit()) {
          std::fprintf(stderr, "sphx-gui: error: cannot write %s\n", cli.value(shot).toLocal8Bit().constData());
          code = 1;
        } else {
          std::fprintf(stderr, "sphx-gui: screenshot in %s\n", cli.value(shot).toLocal8Bit().constData());
        }
      }
      QApplication::exit(code);
    });
  }
  return QApplication::exec();
}
