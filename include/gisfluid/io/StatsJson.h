#pragma once
/// @file StatsJson.h
/// The `--stats` run summary. Its keys are a contract (shared/DESIGN.md): particles, emitted,
/// removed_outside, guard_corrections, below_terrain, nan_particles, max_density_ratio, steps,
/// sim_time_s, wall_s and stage_ms {neighbors, density, pressure, forces, terrain, integrate,
/// surface, render}; more keys may be added, none renamed.
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "gisfluid/core/Simulation.h"

namespace gisfluid::io {

struct RunInfo {
    long frames = 0;
    double wallSeconds = 0.0;
    std::string scenePath;
    std::string description;
    std::vector<std::string> notes;
    std::size_t surfaceTriangles = 0;  ///< of the last surface built (0 when none was)
    double depthRampTop = 0.0;         ///< the depth colours' top of the last image (m; 0: no image)
    long windowFrames = -1;            ///< frames the window drew (-1: no window)
    double windowSeconds = 0.0;        ///< the window's wall time
    double firstFrameSeconds = -1.0;   ///< from the start to the window's first frame (-1: none)
    bool interrupted = false;          ///< stopped before its end (Ctrl-C, SIGTERM, the window closed)
    std::string interruptedBy;         ///< "SIGINT" | "SIGTERM" | "window closed" ("" when not)
};

nlohmann::json runStats(const Simulation& sim, const RunInfo& run);

}  // namespace gisfluid::io
