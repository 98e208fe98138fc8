#pragma once
/// @file Interrupt.h
/// Ctrl-C keeps the results. The first SIGINT or SIGTERM asks the run to stop after the step in
/// flight (Simulation::setStopFlag); the app then writes every requested output for the time
/// reached and exits 130 (SIGINT) or 143 (SIGTERM), as shells expect. A second signal ends the
/// process at once, after removing the ".partial" files being written (io::removePartialFilesNow).
#include <atomic>

namespace gisfluid::app {

/// Installs the handlers (once). @param quiet no line on stderr when the first signal arrives.
void installInterruptHandlers(bool quiet);

/// Set by the first SIGINT or SIGTERM.
const std::atomic<bool>& stopRequested();

/// The signal that asked to stop (SIGINT, SIGTERM), 0 when none has.
int stopSignal();

/// Asks to stop as a signal would, without one (the window closed): no exit code of a signal.
void requestStop();

}  // namespace gisfluid::app
