#pragma once
/// @file PassiveOpenMp.h
/// Header-only: the programs' first call, so that their OpenMP threads wait passively.
///
/// libgomp's default wait policy spins, then sleeps. On a machine whose cores are also busy with
/// other work a spinning thread burns the time slice its partner needs: one wcsph step at 8k
/// particles took 97 ms instead of 4 (load 5 on 2 cores), a 128k surface rebuild 100-150 ms
/// instead of 21 (docs/performance.md). The solvers run many short parallel passes a step, so
/// gisfluid, gisfluid-bench and gisfluid-validate run passive unless the user set the policy.
/// libgomp reads the variable when it is loaded, hence the re-exec.
#include <cstdlib>

#include <unistd.h>

namespace gisfluid::io {

/// Re-executes the program with OMP_WAIT_POLICY=passive unless the variable is set; returns
/// only when it is set already, or when the re-exec failed (the default policy then stays).
inline void reexecWithPassiveOpenMp(char** argv) {
    if (std::getenv("OMP_WAIT_POLICY")) return;
    setenv("OMP_WAIT_POLICY", "passive", 1);
    execv("/proc/self/exe", argv);
    unsetenv("OMP_WAIT_POLICY");
}

}  // namespace gisfluid::io
