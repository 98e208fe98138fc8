#pragma once
/// @file Simulation.h
/// Owns the particles, the neighbour grid, the solver, the terrain contact and the sources, and
/// advances them: advance(frameDt) takes as many adaptive sub-steps as the frame needs. One step:
///   neighbours (grid build, periodic reorder) → density (2.1) → pressure (EOS) → forces (2.2)
///   → terrain rebound (4.2) → time step → integrate → guard → remove → emit.
/// Only what a scene uses runs: no terrain pass without terrain, no wall pass without a box; the
/// grid covers the fluid's bounding box. Surface extraction is not here (MarchingCubes), so a run
/// that shows no surface never builds one.
#include <algorithm>
#include <atomic>
#include <cstdint>
#include <cmath>
#include <limits>
#include <memory>
#include <string>
#include <unordered_map>
#include <vector>

#include "gisfluid/core/Emitter.h"
#include "gisfluid/core/Heightfield.h"
#include "gisfluid/core/Particles.h"
#include "gisfluid/core/Scene.h"
#include "gisfluid/core/Solver.h"
#include "gisfluid/core/TerrainContact.h"

namespace gisfluid {

/// Everything the simulation needs, with every default resolved (see resolveConfig()).
struct SimulationConfig {
    SolverParams solver;
    ContactParams contact;
    WallBox box;
    float particleRadius = 0.5f;  ///< r (m): rest spacing 2r, kernel support h = 4r
    float cfl = 0.4f;
    double maxDt = 1.0 / 30.0;    ///< upper bound of a step (s), never forced
    double dtFloor = 1.0e-6;      ///< the step is never shorter (a stiffer setting is clamped, with a note)
    NeighborSearch::Kind neighbors = NeighborSearch::Kind::CountingSort;
    int reorderEvery = 16;
    float emissionSpeed = 2.f;    ///< requested nozzle exit speed (m/s)
    double sourceRadius = 0.0;    ///< a source's disc radius (m) unless it sets one; 0: the square nozzle
    double defaultDischarge = 1.0;  ///< m^3/s for sources without one
    float soundSpeed = 30.f;      ///< c of the EOS (m/s)
    std::size_t maxParticles = 4u << 20;  ///< emission stops there (with a note): memory stays bounded
    int maxSubstepsPerFrame = 20000;      ///< a frame ends there (with a note): a stiff setting never hangs
    bool contactFollowsStep = false;      ///< dfsph: rebound stiffness set from each step (resolveConfig)
    double frameDt = 1.0 / 30.0;          ///< time.frame_dt: a source under one particle a frame is noted
    /// A periodic axis (0 x, 1 y, 2 z; -1 none): the flow repeats with period periodicMax -
    /// periodicMin along it, the box's two walls on that axis are open, positions are wrapped
    /// into [periodicMin, periodicMax) after each step, and the solver sees the particles within
    /// h of either face once more across the other as read-only ghosts (appendPeriodicGhosts).
    /// The period must be at least h; wcsph, dfsph and paper on the counting-sort grid.
    int periodicAxis = -1;
    float periodicMin = 0.f, periodicMax = 0.f;
    std::string particleRadiusRule = "scene";  ///< why r is what it is (defaultParticleRadius)
    std::vector<std::string> notes;       ///< what resolving the defaults has to say (the app prints them)
};

/// From this many sources the emission finds the particles standing in a nozzle's columns
/// through an index of the step's particles by coarse cell, not a scan of all of them per layer.
constexpr std::size_t kEmitIndexSources = 8;

/// A source should show as a stream: at least this many particles a second (and one a frame).
constexpr double kVisibleParticlesPerSecond = 20.0;
/// The particles a default radius may cost a run (what runs interactively on a laptop's cores).
constexpr double kDefaultParticleBudget = 200000.0;

/// The default particle radius (fluid.particle_radius absent) and why it is what it is.
struct RadiusChoice {
    float radius = 0.05f;
    std::string rule;   ///< "cell/20" | "smallest source" | "particle budget" | "no terrain"
    std::string note;   ///< "" or why the smallest source could not be shown as a stream
    double expectedParticles = 0.0;  ///< the sources' scheduled volume over the run / (2r)^3
};
/// r = min(cell / 20, r_Q): r_Q makes the smallest source (its constant discharge, or its
/// hydrograph's peak) emit max(20 a second, one a frame), r_Q = 0.999 (Q_min / (8 rate))^(1/3); but
/// never below the radius at which the sources' scheduled volume over the run's length
/// (time.seconds, or time.frames x time.frame_dt) would make kDefaultParticleBudget particles.
/// Kept within the scene key's range [1e-4, 1000] m. Without a terrain cell / 20 reads 0.05 m.
RadiusChoice defaultParticleRadius(const Scene& scene, const Heightfield* terrain);

/// The particles a second that show a source as a stream at frame time frameDt:
/// max(kVisibleParticlesPerSecond, 1 / frameDt).
double visibleParticleRate(double frameDt);

/// The radius at which a source of this discharge shows as a stream (visibleParticleRate):
/// 0.999 (Q / (8 rate))^(1/3).
double visibleRadius(double discharge, double frameDt);

/// Resolves a scene's defaults against its terrain (null for a box-only scene): the particle
/// radius from the DEM's cell and the sources (defaultParticleRadius), the EOS stiffness from
/// the sound speed, the contact stiffness so that its natural frequency equals the fluid's
/// (K = (c / 2r)^2, K_damp = c / 2r).
SimulationConfig resolveConfig(const Scene& scene, const Heightfield* terrain);

/// sum_j W(x_j) over the rest lattice of spacing `spacing` around a particle, with the density
/// kernel of `method` (poly6 for "paper", cubic spline otherwise) and support h, in 1/m^3 (so
/// rho_0 / sum is the particle mass that gives the lattice rho_0).
double restLatticeKernelSum(const std::string& method, float h, float spacing);

/// Why a step had the length it had.
enum class StepLimit { MaxDt, Frame, Cfl, Force, Viscosity, Contact, Floor, Count };
const char* stepLimitName(StepLimit limit);

/// A wcsph / paper step's length and what bounded it, from the step's largest speed and
/// acceleration: Simulation::step's limits, shared with the GPU's step (GpuSimulation). Sound
/// crossing a spacing (CFL), a particle accelerating across a quarter spacing, viscous diffusion
/// over h/2, the contact spring (contactStableDt; infinity without terrain or tank), the frame's
/// last piece halved, and the floor, below which the accelerations are capped (accelerationCap).
struct WcsphStepChoice {
    double dt = 0.0;
    StepLimit limit = StepLimit::MaxDt;
    float accelerationCap = 0.f;  ///< infinity unless the floor binds
};
struct SimulationConfig;
WcsphStepChoice chooseWcsphStep(const SimulationConfig& c, double dtLimit, double vmax, double amax,
                                double contactStableDt);

/// A dfsph step's length and what bounded it (Simulation::stepDfsph), shared with the GPU's
/// step: CFL on the divergence-corrected largest speed vmax only (Bender & Koschier 2017 §5), the
/// gravity step dfsphGravityStep() (Force), at most 64 viscosity sub-cycles (viscousStableDt:
/// DfsphSolver::viscousStableDt()), the contact spring (contactStableDt; infinity without
/// terrain or tank, or when the contact follows the step), the frame's last piece halved, and
/// the floor (Floor; no acceleration cap: the solve has none).
struct DfsphStepChoice {
    double dt = 0.0;
    StepLimit limit = StepLimit::MaxDt;
};
DfsphStepChoice chooseDfsphStep(const SimulationConfig& c, double dtLimit, double vmax, double viscousStableDt,
                                double contactStableDt);
/// The dfsph step from rest: a resting particle moves g dt^2 = (cfl / 4)^2 of a spacing at most.
double dfsphGravityStep(const SimulationConfig& c);
/// The rebound's spring for a dfsph step of dt: with contactFollowsStep the one that follows the
/// step (omega = 1 / (2 dt): K = omega^2, K_d = omega), so it never shortens it; else kStiff and
/// kDamp stay as given (the scene's).
void dfsphStepContact(const SimulationConfig& c, float dt, float& kStiff, float& kDamp);

struct SimulationCounters {
    std::uint64_t steps = 0;
    std::uint64_t emitted = 0;            ///< particles released by sources and blocks
    std::uint64_t removedOutside = 0;     ///< left the DEM's extent (or fell past the domain)
    std::uint64_t removedNodata = 0;      ///< drained through a nodata hole
    std::uint64_t guardCorrections = 0;   ///< times the guard put a particle back on the surface
    std::uint64_t belowTerrain = 0;       ///< particles under the surface after a step, summed: 0
    std::uint64_t nanParticles = 0;       ///< particles with a non-finite state, removed: 0
    std::uint64_t accelerationClamps = 0; ///< accelerations cut to keep the floor step stable
    std::uint64_t emissionCapped = 0;     ///< layers not released because maxParticles was reached
    std::uint64_t framesCut = 0;          ///< frames ended at maxSubstepsPerFrame
    // dfsph (Dfsph.h): the pressure solves
    std::uint64_t densityIterations = 0;     ///< constant-density solver iterations, summed over steps
    std::uint64_t divergenceIterations = 0;  ///< divergence-free solver iterations, summed
    std::uint64_t iterationCaps = 0;         ///< solves stopped at fluid.max_iterations above their bound
    std::uint64_t speedClamps = 0;           ///< particle-steps slowed to 1.5 x the free fall over the scene
    double densityErrorSum = 0.0;            ///< sum over steps of the density solve's final average error
    double densityErrorMax = 0.0;            ///< the largest of those (fraction of rho_0)
    double simTime = 0.0;                 ///< s
    double maxDensityRatio = 0.0;         ///< max rho_i / rho_0 seen
    double maxSpeed = 0.0;                ///< max |v| seen (m/s)
    double emittedVolume = 0.0;           ///< m^3 (particles x (2r)^3)
    double scheduledVolume = 0.0;         ///< ∫ Q dt over the sources (m^3)
    double dtMin = std::numeric_limits<double>::infinity();
    double dtMax = 0.0;
    std::uint64_t stepLimits[int(StepLimit::Count)] = {};
    /// A step of dt from t0, bounded by `limit`, counted (the CPU's and the GPU's steps alike).
    void countStep(double t0, double dt, StepLimit limit) {
        simTime = t0 + dt;
        ++steps;
        ++stepLimits[int(limit)];
        dtMin = std::min(dtMin, dt);
        dtMax = std::max(dtMax, dt);
    }
};

class Simulation {
public:
    /// @param terrain may be null (a box-only validation scene)
    Simulation(const SimulationConfig& config, std::shared_ptr<const Heightfield> terrain);

    /// Adds a source at a DEM-CRS position (local metres for a synthetic terrain). Throws
    /// InputError naming the position when it lies outside the DEM, over nodata, or (with an
    /// elevation) inside the terrain. @return its index
    std::size_t addSource(const SourceSpec& spec, float elevation = std::numeric_limits<float>::quiet_NaN());
    /// The same in local metres.
    /// `radius` > 0: the discharge enters over a disc of that radius (m), 0: the square nozzle of
    /// area Q / emission speed, < 0: config.sourceRadius.
    /// A source that emits less than one particle a frame (config.frameDt) is noted (takeNotes),
    /// with the radius that would show it; `label` names it there ("" = "source <index>").
    std::size_t addSourceLocal(float x, float z, double discharge, double start = 0.0,
                               double end = std::numeric_limits<double>::infinity(),
                               float elevation = std::numeric_limits<float>::quiet_NaN(),
                               const std::string& label = "", double radius = -1.0);
    /// Removes the source nearest to local (x, z); false when there is none.
    bool removeNearestSource(float x, float z);
    const std::vector<Emitter>& sources() const { return m_sources; }
    /// The sources' emission over [t0, t1) as step() does it, for a device that keeps the
    /// particles elsewhere (GpuSimulation): `nearby` holds at least the particles that may stand
    /// in a source's columns (emission reads nothing else of the particles: any superset gives
    /// the same new particles), `elsewhere` how many more there are (they count against
    /// fluid.max_particles). The sources' state, the emission counters and highestTop() advance
    /// as in step(); this Simulation's own particles are replaced by `nearby` and left empty.
    /// @return the particles emitted, born at t0, as step() would have appended them
    Particles emitBeside(const Particles& nearby, std::size_t elsewhere, double t0, double t1);
    /// Replaces the particles and the counters with a state computed elsewhere (the GPU
    /// device's read-back), so that the GIS outputs and the stats read it as a CPU run's.
    void loadState(const Particles& p, const SimulationCounters& c);
    /// The highest the fluid's top has been (m), where the free fall's bound starts.
    double highestTop() const { return m_highestTop; }

    /// Fills a box (local metres) with particles at rest spacing, skipping points inside the
    /// terrain. Throws InputError when none is left. @return particles added
    std::size_t addBlock(const BlockSpec& block, const std::string& name = "blocks[]");

    /// Advances by frameDt simulated seconds in adaptive sub-steps; returns early, after the
    /// current step, once the stop flag (setStopFlag) is set.
    void advance(double frameDt);
    /// A flag that, once true, ends advance() after the step in flight (Ctrl-C keeps the
    /// results: the app sets it from its signal handler). Null: never stops early.
    void setStopFlag(const std::atomic<bool>* stop) { m_stop = stop; }
    /// A second such flag, a SimulationRunner's (stopNow: a window closed while a frame that takes
    /// seconds is in flight). Set it while no other thread advances the simulation.
    void setCutFlag(const std::atomic<bool>* cut) { m_cut = cut; }
    bool stopRequested() const {
        return (m_stop && m_stop->load(std::memory_order_relaxed)) || (m_cut && m_cut->load(std::memory_order_relaxed));
    }
    /// One step no longer than dtLimit (and time.max_dt). @return the step taken (s)
    double step(double dtLimit);
    /// Removes all particles and restarts time and counters; sources stay.
    void reset();

    const Particles& particles() const { return m_particles; }
    const SimulationCounters& counters() const { return m_counters; }
    StageTimes& stageMs() { return m_ms; }
    const StageTimes& stageMs() const { return m_ms; }
    const SimulationConfig& config() const { return m_config; }
    const Heightfield* terrain() const { return m_terrain.get(); }
    std::shared_ptr<const Heightfield> terrainPtr() const { return m_terrain; }
    const Solver& solver() const { return *m_solver; }
    const NeighborSearch& neighborSearch() const { return m_neighbors; }
    double time() const { return m_counters.simTime; }
    float particleRadius() const { return m_config.particleRadius; }
    float supportRadius() const { return m_config.solver.supportRadius; }
    float particleMass() const { return m_config.solver.particleMass; }
    float restDensity() const { return m_config.solver.restDensity; }
    float particleVolume() const;

    /// Notes said once each (a stiff setting that shortened the step, a clamp); taken by the app.
    std::vector<std::string> takeNotes();

private:
    /// DFSPH's step (Bender & Koschier 2017 Alg. 1, its divergence solve moved to the start
    /// of the step so one neighbour search serves both solves); sets dt and why
    void stepDfsph(double dtLimit, double& dt, StepLimit& limit);
    /// The speed of the free fall over this scene (m/s), at least a nozzle's exit speed: the
    /// dfsph rate limit's scale; speeds over 1.5 x this are clamped (speed_clamps, a note).
    double freeFallSpeed();
    void noteSpeedClamps(std::uint64_t clamps, double bound);
    void emit(double t0, double t1);
    /// The Manning bed's column depths of the particles (m_columnDepth) and, for the sheet
    /// pressure, their gradient into cp; nothing without that bed.
    void setColumnDepths(const Particles& p, ContactParams& cp);
    /// `count` particles of a layer, from its `first`-th centre-most column on, each on top of
    /// what is in its own column (layers leave particle by particle as their volume comes due).
    void emitLayerPart(Emitter& e, std::size_t first, std::size_t count);
    /// The nozzle's columns (k = a n + b), centre-most first.
    static std::vector<int> centreMostColumns(const Emitter& e);
    /// A nozzle's per-column start heights into m_columnY, at least a spacing from the water
    /// (from Emitter::columnGround: a disc's column's own ground + s, the square nozzle's highest
    /// ground + s).
    void columnStarts(const Emitter& e);
    /// The particles by coarse cell at the start of this step's emission, for columnStarts with
    /// kEmitIndexSources or more sources (null with fewer: it scans every particle).
    struct EmitIndex {
        float cell = 1.f;  ///< the cells' side (m)
        /// (cell key, particle) of the particles there when the index was made, by key
        std::vector<std::pair<std::uint64_t, std::uint32_t>> sorted;
        /// the particles emitted since the index was made, by the same cells
        std::unordered_map<std::uint64_t, std::vector<std::uint32_t>> fresh;
        bool built = false;
        static std::uint64_t key(std::int64_t a, std::int64_t b) {
            return (std::uint64_t(std::uint32_t(std::int32_t(a))) << 32) | std::uint32_t(std::int32_t(b));
        }
        std::int64_t cellOf(float v) const { return std::int64_t(std::floor(v / cell)); }
        std::uint64_t keyAt(float x, float z) const { return key(cellOf(x), cellOf(z)); }
    };
    const EmitIndex* emitIndex(float s);
    EmitIndex m_emitIndex;
    void removeLost();
    void noteOnce(int key, const std::string& text);
    /// The neighbour search of a step (with the periodic ghosts appended, when there is an axis).
    void buildNeighbors();
    /// Drops the periodic ghosts (after the solver) and wraps positions (after integration).
    void dropGhosts();
    void wrapPeriodic();

    SimulationConfig m_config;
    WallBox m_walls;  ///< the box the boundary sees: config.box with a periodic axis's walls open
    std::size_t m_realCount = 0;                ///< particles before the ghosts (periodic axis)
    std::vector<std::uint32_t> m_ghostSource;   ///< ghost g copies particle m_ghostSource[g]
    const std::atomic<bool>* m_stop = nullptr;
    const std::atomic<bool>* m_cut = nullptr;
    std::shared_ptr<const Heightfield> m_terrain;
    std::unique_ptr<Solver> m_solver;
    TerrainContact m_contact;
    NeighborSearch m_neighbors;
    Particles m_particles;
    std::vector<Emitter> m_sources;
    SimulationCounters m_counters;
    StageTimes m_ms;
    std::uint32_t m_nextId = 0;
    std::vector<std::uint8_t> m_removeMask;
    std::vector<float> m_columnY;
    std::vector<float> m_columnDepth;  // per particle, the Manning bed's column depth (columnDepths())
    ColumnDepthTable m_columnTable;    // columnDepths()'s table, kept across steps
    std::vector<float> m_columnGradX, m_columnGradZ;  // per particle, its gradient (columnPressure)
    std::vector<std::string> m_notes;
    std::uint32_t m_notedKeys = 0;
    float m_killY = -1.0e30f;
    double m_lastDt = 0.0;
    double m_highestTop = -1.0e30;  ///< the highest the fluid's top has been (m)
};

}  // namespace gisfluid
