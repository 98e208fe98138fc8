#pragma once
/// @file GpuWindow.h
/// fluid.device gpu in the viewer: the water of a GPU run handed to the viewer's GpuFluidNode
/// from the solver's buffers (drawGpuWater, off-screen and in the window alike), and the
/// window's solver (GpuWindowSolver, a viewer::WindowSolver).
///
/// In the window the solver's context is a GLX core 4.5 context on the share list of the
/// window's GLX context (gpu::ComputeContext::ShareGlx), made once the window is realized. The
/// viewer runs single-threaded (ViewerApp), so each update traversal, on the render thread, makes
/// that context current, advances GpuSimulation one frame, extracts the surface (render.surface
/// mesh), glFinish()es and makes the window's context current again; the draw that follows binds
/// the same buffers as vertex arrays. No particle comes back to the CPU for a frame; the
/// sources clicked in the window go to the CPU Simulation beside it (GpuSimulation::host(),
/// through the runner's commands, as the CPU window's PickHandler posts them), which emits
/// into the GPU run.
#include <functional>
#include <memory>
#include <string>

#include <osg/BoundingBox>

#include "gisfluid/core/Simulation.h"
#include "gisfluid/gpu/ComputeContext.h"
#include "gisfluid/gpu/GpuProfiler.h"
#include "gisfluid/gpu/GpuSimulation.h"
#include "gisfluid/gpu/GpuSurface.h"
#include "gisfluid/viewer/GpuWater.h"
#include "gisfluid/viewer/ViewerApp.h"

namespace gisfluid::app {

/// A box that holds all the water a GPU run may have (its positions stay on the GPU): the tank,
/// or the DEM's extent up to twice its relief above its top, with `sim`'s particles (the blocks
/// as filled) in it.
osg::BoundingBox gpuWaterBox(const Simulation& sim);

/// The GPU run's water into the next frame: its passes finished in the solver's context (made
/// current here), then the buffers' names handed to the viewer's GpuFluidNode (no read-back),
/// with the host's sources for the Hud. With a surface, GpuSurface extracts it from the buffers
/// first; `note` says once why a surface is too large to draw. When the context's GpuProfiler
/// is on, the Hud's stage times are the GPU's (the run's totals so far, as the CPU's snapshots
/// carry theirs; the Hud shows their growth a frame). @return what was handed over
viewer::GpuWaterBuffers drawGpuWater(viewer::ViewerApp& app, gpu::ComputeContext& ctx, gpu::GpuSimulation& gpuSim,
                                     gpu::GpuSurface* surface, const Simulation& host, long frame,
                                     const std::function<void(const std::string&)>& note);

/// The objects of a GPU run that the window makes (owned by the caller, who reads the stats
/// from them after the window closes).
struct GpuRun {
    std::unique_ptr<gpu::ComputeContext> context;
    std::unique_ptr<gpu::GpuSimulation> sim;
    std::unique_ptr<gpu::GpuSurface> surface;
};

struct GpuWindowSettings {
    SimulationConfig config;
    std::shared_ptr<const Heightfield> terrain;
    double frameDt = 1.0 / 30.0;
    long maxFrames = -1;       ///< --frames (< 0: none)
    double maxSeconds = -1.0;  ///< --seconds (<= 0: none)
    bool surface = false;      ///< render.surface mesh: GpuSurface
    MarchingCubesSettings surfaceSettings;
    bool quiet = false;
    bool timePasses = false;   ///< --stats: the context's GpuProfiler on (the stats' gpu_pass_ms)
};

class GpuWindowSolver : public viewer::WindowSolver {
public:
    /// host: the CPU Simulation with the scene's sources and blocks (they move to the GPU when
    /// the window opens). afterFrame(f) runs after each frame f, in the solver's context
    /// (progress; the GIS outputs, which read the particles back, when named).
    GpuWindowSolver(GpuRun& run, Simulation& host, GpuWindowSettings settings,
                    std::function<void(long)> afterFrame, std::function<void(const std::string&)> note);
    /// Throws InputError "fluid.device gpu: ..." when the window's GLX gives no 4.5 core context.
    void windowOpened(const viewer::WindowGlContext& gl) override;
    void update(viewer::ViewerApp& app, bool reset, bool advance) override;
    long framesAdvanced() const override { return m_frames; }
    bool finished() const override;
    /// Key f: GpuSimulation::positionSample of at most 4096 positions (as the headless image's
    /// camera), in the solver's context.
    bool waterSample(std::vector<float>& x, std::vector<float>& y, std::vector<float>& z) override;

private:
    void makeSimulation();
    GpuRun& m_run;
    Simulation& m_host;
    GpuWindowSettings m_settings;
    std::function<void(long)> m_afterFrame;
    std::function<void(const std::string&)> m_note;
    long m_frames = 0;
    bool m_drawn = false;  ///< the water of the current state handed to the viewer
    viewer::GpuWaterBuffers m_buffers;  ///< what it was
    std::string m_device;
};

}  // namespace gisfluid::app
