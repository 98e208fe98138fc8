// displayAvailable() lives alone here: Xlib's macros (None, Status, ...) clash with the rest.
#include <X11/Xlib.h>
#include <cstdlib>

namespace gisfluid::viewer {

bool displayAvailable() {
    const char* name = std::getenv("DISPLAY");
    if (!name || !*name) return false;
    Display* d = XOpenDisplay(name);
    if (!d) return false;
    XCloseDisplay(d);
    return true;
}

}  // namespace gisfluid::viewer
