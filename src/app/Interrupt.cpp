/// @file Interrupt.cpp
/// The SIGINT / SIGTERM handlers (see Interrupt.h). Everything a handler touches is
/// async-signal-safe: lock-free atomics, write(2), unlink(2) through removePartialFilesNow, _exit.
#include "Interrupt.h"

#include <signal.h>
#include <unistd.h>

#include <cstring>

#include "gisfluid/io/FileGuard.h"

namespace gisfluid::app {

namespace {

std::atomic<bool> g_stop{false};
std::atomic<int> g_signal{0};
bool g_quiet = false;

void onSignal(int sig) {
    int expected = 0;
    if (!g_signal.compare_exchange_strong(expected, sig)) {
        // the second signal: no more waiting; what is half written goes
        io::removePartialFilesNow();
        static const char msg[] = "\ngisfluid: stopped at once; partial files removed\n";
        if (!g_quiet) (void)!::write(STDERR_FILENO, msg, sizeof msg - 1);
        ::_exit(128 + sig);
    }
    g_stop.store(true);
    static const char msg[] =
        "\ngisfluid: stopping after this step and writing the results (again to stop at once)\n";
    if (!g_quiet) (void)!::write(STDERR_FILENO, msg, sizeof msg - 1);
}

}  // namespace

void installInterruptHandlers(bool quiet) {
    g_quiet = quiet;
    struct sigaction sa;
    std::memset(&sa, 0, sizeof sa);
    sa.sa_handler = onSignal;
    sigemptyset(&sa.sa_mask);
    sa.sa_flags = SA_RESTART;
    sigaction(SIGINT, &sa, nullptr);
    sigaction(SIGTERM, &sa, nullptr);
}

const std::atomic<bool>& stopRequested() { return g_stop; }

int stopSignal() { return g_signal.load(); }

void requestStop() { g_stop.store(true); }

}  // namespace gisfluid::app
