// requireDisplay(): Xlib alone in this file (its macros, None, Bool, ...,
// break MRPT's headers).
#include <X11/Xlib.h>

#include <cstdlib>
#include <string>

#include "formsim/core/error.h"
#include "formsim/viz/viewer.h"

namespace formsim::viz {

void requireDisplay(const std::string& flag) {
  const char* d = std::getenv("DISPLAY");
  if (d == nullptr || *d == '\0')
    throw InputError(flag +
                     ": no X display: DISPLAY is not set (the 3-D window "
                     "needs a desktop session, or a virtual X server: "
                     "xvfb-run -a ...)");
  Display* x = XOpenDisplay(nullptr);
  if (x == nullptr)
    throw InputError(flag +
                     ": cannot open the X display DISPLAY=" + std::string(d) +
                     " (is the X server running and may this user connect "
                     "to it?)");
  XCloseDisplay(x);
}

}  // namespace formsim::viz
