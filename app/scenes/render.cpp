#include "render.hpp"

#include <X11/Xlib.h>
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>
#include <vtkNew.h>
#include <vtkRenderWindow.h>
#include <vtkRenderer.h>
#include <vtkUnsignedCharArray.h>
#include <vtkWindowToImageFilter.h>
#include <vtkImageData.h>

#include <cstdlib>
#include <cstring>
#include <mutex>
#include <stdexcept>
#include <string>

#include "vtk_figure.hpp"

namespace sphx::scenes {

namespace {

pid_t g_xvfb = -1;

// One connection is kept open for the life of the process. An X server resets itself when its last
// client leaves, and a connection attempted during that reset fails: VTK would then abort. Holding a
// connection means the server never resets under us.
Display* g_keepAlive = nullptr;

bool connect(const char* display, int attempts) {
  for (int i = 0; i < attempts; ++i) {
    if (Display* dpy = XOpenDisplay(display)) {
      if (g_keepAlive != nullptr) XCloseDisplay(g_keepAlive);
      g_keepAlive = dpy;
      return true;
    }
    usleep(100000);
  }
  return false;
}

void stopXvfb() {
  if (g_xvfb > 0) {
    kill(g_xvfb, SIGTERM);
    waitpid(g_xvfb, nullptr, 0);
    g_xvfb = -1;
  }
}

// Starts `Xvfb -displayfd`, which picks a free display number and writes it to the pipe when ready.
std::string startXvfb() {
  int fds[2];
  if (pipe(fds) != 0) throw std::runtime_error(std::string("cannot start Xvfb: pipe: ") + std::strerror(errno));
  const pid_t pid = fork();
  if (pid < 0) throw std::runtime_error(std::string("cannot start Xvfb: fork: ") + std::strerror(errno));
  if (pid == 0) {
    prctl(PR_SET_PDEATHSIG, SIGTERM);  // never outlive the renderer
    close(fds[0]);
    const int devnull = open("/dev/null", O_RDWR);
    if (devnull >= 0) {
      dup2(devnull, STDIN_FILENO);
      dup2(devnull, STDOUT_FILENO);
      dup2(devnull, STDERR_FILENO);
    }
    const std::string fd = std::to_string(fds[1]);
    execlp("Xvfb", "Xvfb", "-displayfd", fd.c_str(), "-screen", "0", "1920x1200x24", "-nolisten", "tcp", "-noreset",
           static_cast<char*>(nullptr));
    _exit(127);
  }
  close(fds[1]);
  g_xvfb = pid;
  std::atexit(stopXvfb);
  std::string number;
  pollfd pfd{fds[0], POLLIN, 0};
  while (number.empty() || number.back() != '\n') {
    if (poll(&pfd, 1, 15000) <= 0) break;
    char c = 0;
    if (read(fds[0], &c, 1) != 1) break;
    number += c;
  }
  close(fds[0]);
  if (number.empty() || number.back() != '\n') {
    int status = 0;
    const bool exited = waitpid(pid, &status, WNOHANG) == pid;
    g_xvfb = exited ? -1 : g_xvfb;
    stopXvfb();
    if (exited && WIFEXITED(status) && WEXITSTATUS(status) == 127)
      throw std::runtime_error("no X display, and Xvfb is not installed (Debian package xvfb)");
    throw std::runtime_error("no X display, and a private Xvfb did not start");
  }
  number.pop_back();
  const std::string display = ":" + number;
  if (!connect(display.c_str(), 50)) {
    stopXvfb();
    throw std::runtime_error("no X display, and the private Xvfb " + display + " accepts no connection");
  }
  setenv("DISPLAY", display.c_str(), 1);
  return display;
}

}  // namespace

bool displayAvailable() {
  const char* d = std::getenv("DISPLAY");
  if (d == nullptr || *d == '\0') return false;
  if (g_keepAlive != nullptr && std::string(DisplayString(g_keepAlive)) == d) return true;
  return connect(d, 3);
}

std::string ensureDisplay() {
  static std::mutex m;
  const std::lock_guard<std::mutex> lock(m);
  if (displayAvailable()) return std::string(g_xvfb > 0 ? "private Xvfb " : "existing ") + std::getenv("DISPLAY");
  return "private Xvfb " + startXvfb();
}

Image renderFigure(const Figure& figure, int w, int h, const FigureStyle& style) {
  if (w < 16 || h < 16 || w > 8192 || h > 8192) throw std::invalid_argument("image size must lie in 16 … 8192 pixels");
  ensureDisplay();
  FigureView view;
  view.setStyle(style);
  view.setFigure(figure);
  view.resize(w, h);
  vtkNew<vtkRenderWindow> window;
  window->SetOffScreenRendering(1);
  window->SetMultiSamples(0);
  window->SetSize(w, h);
  window->AddRenderer(view.renderer());
  window->Render();
  vtkNew<vtkWindowToImageFilter> grab;
  grab->SetInput(window);
  grab->SetInputBufferTypeToRGB();
  grab->ReadFrontBufferOff();
  grab->Update();
  vtkImageData* data = grab->GetOutput();
  Image img;
  img.width = w;
  img.height = h;
  img.rgb.resize(3 * static_cast<std::size_t>(w) * static_cast<std::size_t>(h));
  const auto* src = static_cast<const std::uint8_t*>(data->GetScalarPointer());
  const std::size_t row = 3 * static_cast<std::size_t>(w);
  for (int y = 0; y < h; ++y)
    std::memcpy(img.rgb.data() + static_cast<std::size_t>(y) * row, src + static_cast<std::size_t>(h - 1 - y) * row, row);
  window->RemoveRenderer(view.renderer());
  return img;
}

}  // namespace sphx::scenes
