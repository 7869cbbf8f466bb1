#pragma once
// `sphx-gui --latency-report`: switches the kernel selector (to wendland-c6 and back) and moves each
// slider programmatically, and times the interval from the change to the new frame being painted;
// prints one JSON line per control and the longest stall of the event loop meanwhile.
#include <QObject>
#include <QString>

namespace sphx::gui {

class MainWindow;

// Runs the report (blocking in a local event loop) and returns the JSON lines.
QStringList runLatencyReport(MainWindow& window, int movesPerSlider = 7);

// Waits in the event loop until the window shows the result of its latest request; false on timeout.
bool waitForView(MainWindow& window, int timeoutMs);

}  // namespace sphx::gui
