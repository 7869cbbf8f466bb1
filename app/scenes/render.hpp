#pragma once
// Off-screen rendering of a figure. VTK here is built for X11 only, so rendering needs an X display:
// ensureDisplay() uses $DISPLAY when it answers and otherwise starts a private Xvfb, so that creating a
// render window can never abort the process.
#include <string>

#include "figure.hpp"
#include "vtk_figure.hpp"
#include "image.hpp"

namespace sphx::scenes {

// Makes $DISPLAY point to a working X server: the current one if it accepts a connection, else a
// private Xvfb started now and stopped when the process exits. Returns a description ("existing :0",
// "private Xvfb :12"). Throws std::runtime_error with the reason when neither is possible.
std::string ensureDisplay();
// True if $DISPLAY names a server that accepts a connection (never aborts).
bool displayAvailable();

// Renders the figure at w × h pixels off-screen (calls ensureDisplay()), in the publication style
// unless another is asked for.
Image renderFigure(const Figure& figure, int w, int h, const FigureStyle& style = {});

}  // namespace sphx::scenes
