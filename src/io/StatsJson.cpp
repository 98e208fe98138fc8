#include "gisfluid/io/StatsJson.h"

#include <sys/resource.h>

#include <cmath>

namespace gisfluid::io {

nlohmann::json runStats(const Simulation& sim, const RunInfo& run) {
    const SimulationCounters& c = sim.counters();
    const StageTimes& ms = sim.stageMs();
    const SimulationConfig& cfg = sim.config();
    nlohmann::json j;
    j["particles"] = sim.particles().size();
    j["emitted"] = c.emitted;
    j["removed_outside"] = c.removedOutside;
    j["removed_nodata"] = c.removedNodata;
    j["guard_corrections"] = c.guardCorrections;
    j["below_terrain"] = c.belowTerrain;
    j["nan_particles"] = c.nanParticles;
    j["max_density_ratio"] = c.maxDensityRatio;
    j["max_speed_m_s"] = c.maxSpeed;
    j["steps"] = c.steps;
    j["frames"] = run.frames;
    j["sim_time_s"] = c.simTime;
    j["wall_s"] = run.wallSeconds;
    if (run.windowFrames >= 0) {
        // the window draws at its own rate, the solver runs on its own thread (issue 19)
        j["window_frames_drawn"] = run.windowFrames;
        j["window_fps"] = run.windowSeconds > 0.0 ? double(run.windowFrames) / run.windowSeconds : 0.0;
        if (run.firstFrameSeconds >= 0.0) j["window_first_frame_s"] = run.firstFrameSeconds;
    }
    {   // the process's peak memory so far (Linux: ru_maxrss in KiB)
        struct rusage ru;
        if (getrusage(RUSAGE_SELF, &ru) == 0) j["peak_memory_mb"] = double(ru.ru_maxrss) / 1024.0;
    }
    // Ctrl-C keeps the results: every output holds the state at sim_time_s, and this says so
    j["interrupted"] = run.interrupted;
    if (run.interrupted) {
        j["interrupted_by"] = run.interruptedBy;
        j["interrupted_at_s"] = c.simTime;
    }
    j["stage_ms"] = {{"neighbors", ms.neighbors}, {"density", ms.density},   {"pressure", ms.pressure},
                     {"forces", ms.forces},       {"terrain", ms.terrain},   {"integrate", ms.integrate},
                     {"emit", ms.emit},           {"surface", ms.surface},   {"render", ms.render},
                     {"results", ms.results}};
    j["dt_min_s"] = std::isfinite(c.dtMin) ? c.dtMin : 0.0;
    j["dt_max_s"] = c.dtMax;
    nlohmann::json limits = nlohmann::json::object();
    for (int i = 0; i < int(StepLimit::Count); ++i) limits[stepLimitName(StepLimit(i))] = c.stepLimits[i];
    j["step_limits"] = limits;
    j["acceleration_clamps"] = c.accelerationClamps;
    j["emission_capped_layers"] = c.emissionCapped;
    j["frames_cut"] = c.framesCut;
    // the pressure solves of dfsph (0 for the methods with an equation of state)
    const double steps = c.steps > 0 ? double(c.steps) : 1.0;
    j["density_iterations_avg"] = double(c.densityIterations) / steps;
    j["divergence_iterations_avg"] = double(c.divergenceIterations) / steps;
    j["iteration_caps"] = c.iterationCaps;
    j["speed_clamps"] = c.speedClamps;
    j["density_error_avg"] = c.densityErrorSum / steps;
    j["density_error_max"] = c.densityErrorMax;
    j["emitted_volume_m3"] = c.emittedVolume;
    j["scheduled_volume_m3"] = c.scheduledVolume;
    j["method"] = sim.solver().name();
    j["neighbor_search"] = sim.neighborSearch().name();
    j["particle_radius_m"] = cfg.particleRadius;
    j["particle_radius_rule"] = cfg.particleRadiusRule;  // why: scene, cell/20, smallest source, particle budget
    j["support_radius_m"] = cfg.solver.supportRadius;
    j["particle_mass_kg"] = cfg.solver.particleMass;
    j["sound_speed_m_s"] = cfg.soundSpeed;
    j["stiffness"] = cfg.solver.stiffness;
    j["k_stiff"] = cfg.contact.kStiff;
    j["k_damp"] = cfg.contact.kDamp;
    j["bed_friction"] = !cfg.contact.bed.enabled ? "none" : cfg.contact.bed.manning ? "manning" : "log_law";
    j["bed_roughness_m"] = cfg.contact.bed.enabled ? cfg.contact.bed.roughness : 0.f;
    const GridGeometry& g = sim.neighborSearch().geometry();
    j["grid"] = {{"cells_x", g.dimX}, {"cells_y", g.dimY}, {"cells_z", g.dimZ}, {"hashed", g.hashed},
                 {"table_size", g.tableSize}, {"cell_size_m", g.cellSize}};
    j["surface_triangles"] = run.surfaceTriangles;
    if (run.depthRampTop > 0.0) j["depth_ramp_top_m"] = run.depthRampTop;
    nlohmann::json sources = nlohmann::json::array();
    for (const Emitter& e : sim.sources())
        sources.push_back({{"x", e.mapX}, {"y", e.mapY}, {"discharge_m3_s", e.discharge},
                           {"nozzle", e.nozzle}, {"exit_speed_m_s", e.exitSpeed},
                           {"emitted_volume_m3", e.emittedVolume}, {"emitted_particles", e.emittedParticles}});
    j["sources"] = sources;
    if (const Heightfield* t = sim.terrain()) {
        j["terrain"] = {{"file", t->sourceName}, {"cols", t->cols()}, {"rows", t->rows()},
                        {"dx_m", t->dx()}, {"dz_m", t->dz()}, {"min_elevation_m", t->minHeight()},
                        {"max_elevation_m", t->maxHeight()}, {"geographic", t->frame.geographic},
                        {"has_crs", !t->frame.crsWkt.empty()}};
        if (t->read.sourceCols > 0)  // what of the raster was read, at what resolution (issue 19)
            j["terrain"]["read"] = {{"raster_cols", t->read.sourceCols}, {"raster_rows", t->read.sourceRows},
                                    {"first_col", t->read.firstCol}, {"first_row", t->read.firstRow},
                                    {"pixels_per_node", t->read.pixelsPerNode},
                                    {"full_resolution", t->read.pixelsPerNode <= 1.0 + 1e-9},
                                    {"around_sources", t->read.aroundSources}};
        if (t->hasBedRoughness()) {  // a roughness raster (terrain.manning_raster) on its nodes
            j["terrain"]["manning_raster"] = t->bedRoughnessName;
            j["terrain"]["manning_raster_coverage"] = t->bedRoughnessCoverage();
            j["terrain"]["bed_roughness_m_max"] = t->bedRoughnessMax();
        }
    }
    if (!run.scenePath.empty()) j["scene"] = run.scenePath;
    if (!run.description.empty()) j["description"] = run.description;
    j["notes"] = run.notes;
    return j;
}

}  // namespace gisfluid::io
