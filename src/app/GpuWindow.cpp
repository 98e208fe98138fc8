#include "GpuWindow.h"

#include <algorithm>
#include <cmath>

#include "gisfluid/core/Error.h"
#include "gisfluid/viewer/GpuWater.h"

namespace gisfluid::app {

osg::BoundingBox gpuWaterBox(const Simulation& sim) {
    osg::BoundingBox box;
    const SimulationConfig& c = sim.config();
    if (c.box.enabled) {
        box.expandBy(osg::Vec3(c.box.min[0], c.box.min[1], c.box.min[2]));
        box.expandBy(osg::Vec3(c.box.max[0], c.box.max[1], c.box.max[2]));
    }
    if (const Heightfield* t = sim.terrain()) {
        const float relief = std::max(1.f, t->maxHeight() - t->minHeight());
        box.expandBy(osg::Vec3(0.f, t->minHeight(), 0.f));
        box.expandBy(osg::Vec3(float(t->extentX()), t->maxHeight() + 2.f * relief, float(t->extentZ())));
    }
    const Particles& p = sim.particles();
    for (std::size_t i = 0; i < p.size(); ++i) box.expandBy(osg::Vec3(p.x[i], p.y[i], p.z[i]));
    return box;
}

viewer::GpuWaterBuffers drawGpuWater(viewer::ViewerApp& app, gpu::ComputeContext& ctx, gpu::GpuSimulation& gpuSim,
                  gpu::GpuSurface* surface, const Simulation& host, long frame,
                  const std::function<void(const std::string&)>& note) {
    ctx.makeCurrent();
    viewer::GpuWaterBuffers b;
    b.x = gpuSim.positionBuffer(0);
    b.y = gpuSim.positionBuffer(1);
    b.z = gpuSim.positionBuffer(2);
    b.count = std::uint32_t(gpuSim.size());
    if (surface) {
        const bool wasSkipped = surface->skipped();
        b.surfaceVertices = 3 * surface->extract(gpuSim);
        b.surface = surface->vertexBuffer();
        if (surface->skipped() && !wasSkipped)
            note("the GPU surface is not drawn: " + surface->skipReason() + " (render.cell_size larger, or the cpu device)");
    }
    ctx.finish();  // complete before the viewer's context binds the buffers
    // the viewer's depth ramp grows with it: one word, after the wait above
    if (surface && b.surfaceVertices > 0) b.surfaceDeepest = surface->deepestDepth();
    StageTimes stageMs;
    gpu::GpuProfiler& prof = ctx.profiler();
    if (prof.enabled()) {
        prof.collect();  // after the glFinish: nothing left to wait for
        stageMs = gpu::GpuSimulation::stageTimes(prof.passes());
        app.setStageTimesUntimed("");
    } else {
        // not zeros: the passes are timed only where that costs no wait, or with --stats
        app.setStageTimesUntimed(!prof.available() ? "the GPU has no timestamps" : "a software renderer; --stats times them");
    }
    app.setGpuWater(b, gpuWaterBox(host), gpuSim.time(), frame, gpuSim.counters(), host.sources(), stageMs);
    return b;
}

GpuWindowSolver::GpuWindowSolver(GpuRun& run, Simulation& host, GpuWindowSettings settings,
                                 std::function<void(long)> afterFrame, std::function<void(const std::string&)> note)
    : m_run(run), m_host(host), m_settings(std::move(settings)), m_afterFrame(std::move(afterFrame)),
      m_note(std::move(note)) {}

void GpuWindowSolver::makeSimulation() {
    // the host's blocks and sources move to / emit into the new run (GpuSimulation.h)
    m_run.sim = std::make_unique<gpu::GpuSimulation>(*m_run.context, m_settings.config, m_settings.terrain, m_host);
}

void GpuWindowSolver::windowOpened(const viewer::WindowGlContext& gl) {
    if (!gl.display || !gl.glxContext)
        throw InputError("fluid.device gpu: the window is not an X11 GLX window; run it with --headless");
    try {
        m_run.context = std::make_unique<gpu::ComputeContext>(gpu::ComputeContext::ShareGlx{gl.display, gl.glxContext});
        // timed for --stats, and for the Hud's stage times wherever the timing costs no wait (a
        // hardware driver; llvmpipe waits for each pass: GpuProfiler::waitsForEachPass)
        gpu::GpuProfiler& prof = m_run.context->profiler();
        if (m_settings.timePasses && !prof.enable(true))
            m_note("--stats: the GPU passes are not timed (" + prof.unavailableReason() + ")");
        else if (!m_settings.timePasses && prof.available() && !prof.waitsForEachPass())
            prof.enable(true);
        makeSimulation();
        if (m_settings.surface)
            m_run.surface = std::make_unique<gpu::GpuSurface>(*m_run.context, m_settings.surfaceSettings,
                                                              m_settings.terrain.get(), m_settings.config.particleRadius);
        m_run.context->releaseCurrent();
    } catch (const gpu::GpuError& e) {
        if (m_run.context) m_run.context->releaseCurrent();
        throw InputError(std::string("fluid.device gpu: ") + e.what());
    }
    m_device = std::string("gpu: ") + m_run.context->renderer() + ", " + m_run.context->kind();
    if (!m_settings.quiet)
        m_note(std::string("fluid.device gpu: ") + m_run.context->renderer() + " (" + m_run.context->kind() +
               ", sharing the window's objects)");
}

bool GpuWindowSolver::finished() const {
    if (m_settings.maxFrames >= 0 && m_frames >= m_settings.maxFrames) return true;
    return m_settings.maxSeconds > 0.0 && m_run.sim && m_run.sim->time() >= m_settings.maxSeconds - 1e-9;
}

void GpuWindowSolver::update(viewer::ViewerApp& app, bool reset, bool advance) {
    if (!m_run.sim) return;
    gpu::ComputeContext& ctx = *m_run.context;
    ctx.makeCurrent();
    try {
        if (reset) {
            // key r: the water goes, time restarts, the sources stay (the host's reset has run)
            m_run.sim.reset();
            makeSimulation();
            m_drawn = false;
        }
        if (advance) {
            m_run.sim->advance(m_settings.frameDt);
            ++m_frames;
            if (m_afterFrame) m_afterFrame(m_frames);
            m_drawn = false;
        }
        if (!m_drawn) {
            app.setDeviceLabel(m_device);
            m_buffers = drawGpuWater(app, ctx, *m_run.sim, m_run.surface.get(), m_host, m_frames, m_note);
            m_drawn = true;
        } else {
            // paused: the same buffers; the sources (a click, a removal) as they are now
            app.setGpuWater(m_buffers, gpuWaterBox(m_host), m_run.sim->time(), m_frames, m_run.sim->counters(),
                            m_host.sources());
        }
    } catch (...) {
        ctx.releaseCurrent();
        throw;
    }
    ctx.releaseCurrent();  // the window's context (or none) as OSG left it
}

bool GpuWindowSolver::waterSample(std::vector<float>& x, std::vector<float>& y, std::vector<float>& z) {
    if (!m_run.sim || m_run.sim->size() == 0) return false;
    gpu::ComputeContext& ctx = *m_run.context;
    ctx.makeCurrent();
    try {
        m_run.sim->positionSample(4096, x, y, z);
    } catch (...) {
        ctx.releaseCurrent();
        throw;
    }
    ctx.releaseCurrent();  // the window's context, as OSG left it
    return !x.empty();
}

}  // namespace gisfluid::app
