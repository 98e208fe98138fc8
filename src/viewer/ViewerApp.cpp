#include "gisfluid/viewer/ViewerApp.h"

#include <osg/FrameBufferObject>
#include <osg/GL>
#include <osg/Geode>
#include <osg/Geometry>
#include <osg/LineWidth>
#include <osg/NodeCallback>
#include <osg/Viewport>
#include <osgDB/DatabasePager>
#include <osgGA/TerrainManipulator>
#include <dlfcn.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <stdexcept>
#include <thread>

#include "gisfluid/core/Error.h"
#include "gisfluid/viewer/FrameRecorder.h"
#include "gisfluid/viewer/GlDispatch.h"
#include "gisfluid/viewer/GpuWater.h"
#include "gisfluid/viewer/Hud.h"
#include "gisfluid/viewer/OffscreenContext.h"
#include "gisfluid/viewer/PickHandler.h"
#include "gisfluid/viewer/PngWriter.h"
#include "gisfluid/viewer/SceneFrame.h"
#include "gisfluid/viewer/SimulationCallback.h"
#include "gisfluid/viewer/SourceMarkers.h"
#include "gisfluid/viewer/TerrainNode.h"

namespace gisfluid::viewer {
namespace {
/// How much one wheel notch changes the camera's distance (OSG's own default step).
constexpr double kWheelZoomStep = 0.1;

/// A scene's tank (its "box") where it has no terrain: its floor, a muted grey, and its twelve
/// edges, so the water of a dam break stands on something and its walls read (in the world
/// frame's simulation coordinates; unlit: it is a frame of reference, not a surface to shade).
osg::ref_ptr<osg::Geode> tankNode(const gisfluid::WallBox& b) {
    const float x0 = b.min[0], y0 = b.min[1], z0 = b.min[2], x1 = b.max[0], y1 = b.max[1], z1 = b.max[2];
    auto floor = osg::ref_ptr<osg::Geometry>(new osg::Geometry);
    auto fv = osg::ref_ptr<osg::Vec3Array>(new osg::Vec3Array);
    for (const osg::Vec3& v : {osg::Vec3(x0, y0, z0), osg::Vec3(x1, y0, z0), osg::Vec3(x1, y0, z1), osg::Vec3(x0, y0, z1)})
        fv->push_back(v);
    floor->setVertexArray(fv.get());
    auto fc = osg::ref_ptr<osg::Vec4Array>(new osg::Vec4Array);
    fc->push_back(osg::Vec4(0.62f, 0.62f, 0.60f, 1.f));
    floor->setColorArray(fc.get(), osg::Array::BIND_OVERALL);
    floor->addPrimitiveSet(new osg::DrawArrays(GL_QUADS, 0, 4));
    auto edges = osg::ref_ptr<osg::Geometry>(new osg::Geometry);
    auto ev = osg::ref_ptr<osg::Vec3Array>(new osg::Vec3Array);
    const osg::Vec3 c[8] = {{x0, y0, z0}, {x1, y0, z0}, {x1, y0, z1}, {x0, y0, z1},
                            {x0, y1, z0}, {x1, y1, z0}, {x1, y1, z1}, {x0, y1, z1}};
    const int e[12][2] = {{0, 1}, {1, 2}, {2, 3}, {3, 0}, {4, 5}, {5, 6}, {6, 7}, {7, 4}, {0, 4}, {1, 5}, {2, 6}, {3, 7}};
    for (const auto& k : e) {
        ev->push_back(c[k[0]]);
        ev->push_back(c[k[1]]);
    }
    edges->setVertexArray(ev.get());
    auto ec = osg::ref_ptr<osg::Vec4Array>(new osg::Vec4Array);
    ec->push_back(osg::Vec4(0.25f, 0.27f, 0.30f, 1.f));
    edges->setColorArray(ec.get(), osg::Array::BIND_OVERALL);
    edges->addPrimitiveSet(new osg::DrawArrays(GL_LINES, 0, GLsizei(ev->size())));
    auto geode = osg::ref_ptr<osg::Geode>(new osg::Geode);
    geode->setName("tank (the scene's box)");
    geode->addDrawable(floor.get());
    geode->addDrawable(edges.get());
    osg::StateSet* ss = geode->getOrCreateStateSet();
    ss->setMode(GL_LIGHTING, osg::StateAttribute::OFF | osg::StateAttribute::PROTECTED);
    ss->setMode(GL_CULL_FACE, osg::StateAttribute::OFF);
    ss->setAttributeAndModes(new osg::LineWidth(1.5f));
    return geode;
}
}  // namespace

/// Update callback of the HUD: it refreshes the text after the root's SimulationCallback has
/// advanced the frame (the root's callback traverses its children last), so the text shows this
/// frame's time and stage times, not the previous frame's.
class HudUpdater : public osg::NodeCallback {
public:
    explicit HudUpdater(ViewerApp& app) : m_app(app) {}
    void operator()(osg::Node* node, osg::NodeVisitor* nv) override {
        m_app.refreshHud();
        traverse(node, nv);
    }

private:
    ViewerApp& m_app;
};

/// glXGetProcAddressARB as a GlProcAddress, looked up at run time (glvnd's libGLX, loaded with
/// OSG's libosgViewer): the viewer links no GLX library itself, and no Xlib header here.
void* glxProcAddress(const char* name) {
    using Fn = void* (*)(const unsigned char*);
    static const Fn getProc = reinterpret_cast<Fn>(dlsym(RTLD_DEFAULT, "glXGetProcAddressARB"));
    return getProc ? getProc(reinterpret_cast<const unsigned char*>(name)) : nullptr;
}

/// Initial draw callback of the main camera where OSG's GL calls are forwarded to the window's
/// context (GlDispatch.h): the table set again at the start of each frame's draw, on the drawing
/// thread (SingleThreaded: this one), since a context made current here in between (the GPU
/// solver's, in the update traversal) may have replaced it on Mesa. Counts how often it had;
/// as the post-draw callback (after the scene and the Hud), how often it was still set there.
class ForwardingCallback : public osg::Camera::DrawCallback {
public:
    ForwardingCallback(GlForwarding& f, bool atStart, long* counts) : m_forward(f), m_atStart(atStart), m_counts(counts) {}
    void operator()(osg::RenderInfo&) const override {
        if (m_atStart) {
            ++m_counts[0];
            if (m_forward.apply()) ++m_counts[1];
        } else if (m_forward.current()) {
            ++m_counts[2];
        }
    }

private:
    GlForwarding& m_forward;
    bool m_atStart;
    long* m_counts;  ///< draws, set again at the start, still set at the end (ViewerApp's)
};

/// Final draw callback of the main camera: reads the frame back (after the Hud is drawn) into
/// memory, and writes it when a file was asked for (key c, or --screenshot at the end).
class CaptureCallback : public osg::Camera::DrawCallback {
public:
    void operator()(osg::RenderInfo& ri) const override {
        bool record = false;
        if (recorder) {
            // At most recordFps drawn frames a wall second (0: every one): frame k is due at
            // k / recordFps s after the start, within a quarter frame (a display's frames
            // jitter), and none is owed after a slow stretch, so there is no burst after it.
            bool due = true;
            if (recordFps > 0.0) {
                const double t = std::chrono::duration<double>(std::chrono::steady_clock::now() - recordStart).count();
                const double tf = t * recordFps;
                due = tf >= recordDue - 0.25;
                if (due) recordDue = std::max(recordDue + 1.0, tf + 0.75);
            }
            record = due && (drawn++ % every == 0);
        }
        if (!keepLast && pendingPath.empty() && !record) return;
        const osg::Viewport* vp = ri.getCurrentCamera()->getViewport();
        if (!vp) return;
        width = int(vp->width());
        height = int(vp->height());
        pixels.resize(std::size_t(width) * std::size_t(height) * 4);
        glPixelStorei(GL_PACK_ALIGNMENT, 1);
        glReadPixels(GLint(vp->x()), GLint(vp->y()), width, height, GL_RGBA, GL_UNSIGNED_BYTE, pixels.data());
        haveFrame = true;
        if (!pendingPath.empty()) {
            try {
                writePng(pendingPath, pixels.data(), width, height, true);
                std::fprintf(stderr, "gisfluid: screenshot %s\n", pendingPath.c_str());
            } catch (const std::exception& e) {
                std::fprintf(stderr, "gisfluid: screenshot: %s\n", e.what());
            }
            pendingPath.clear();
        }
        if (record) {
            try {
                recorder->addFrame(pixels.data(), width, height);
            } catch (const std::exception& e) {
                std::fprintf(stderr, "gisfluid: recording: %s\n", e.what());
                recordFailed = true;  // the app ends the recording after this frame
            }
        }
    }
    FrameRecorder* recorder = nullptr;
    long every = 1;
    double recordFps = 0.0;  ///< the most drawn frames recorded a wall second (0: all)
    std::chrono::steady_clock::time_point recordStart;
    mutable double recordDue = 0.0;  ///< the next frame's due time, in frames of 1 / recordFps
    mutable long drawn = 0;
    mutable bool recordFailed = false;
    mutable std::string pendingPath;
    bool keepLast = false;
    mutable std::vector<unsigned char> pixels;
    mutable int width = 0, height = 0;
    mutable bool haveFrame = false;
};

/// Keys (see ViewerApp.h) and window resizes.
class KeyHandler : public osgGA::GUIEventHandler {
public:
    explicit KeyHandler(ViewerApp& app) : m_app(app) {}
    bool handle(const osgGA::GUIEventAdapter& ea, osgGA::GUIActionAdapter&) override {
        if (ea.getEventType() == osgGA::GUIEventAdapter::RESIZE) {
            if (m_app.m_hud) m_app.m_hud->resize(ea.getWindowWidth(), ea.getWindowHeight());
            if (m_app.m_fluid) m_app.m_fluid->setViewportHeight(float(ea.getWindowHeight()));
            if (m_app.m_gpuFluid) m_app.m_gpuFluid->setViewportHeight(float(ea.getWindowHeight()));
            return false;
        }
        if (ea.getEventType() != osgGA::GUIEventAdapter::KEYDOWN) return false;
        SimulationCallback& sim = *m_app.m_simCallback;
        switch (ea.getKey()) {
            case 'p': sim.setPaused(!sim.paused()); return true;
            case 'n':
                sim.setPaused(true);
                if (m_app.m_windowSolver) m_app.m_stepWanted = true;  // the solver is the render thread's
                else sim.requestStep();
                return true;
            case 'r':
                sim.requestReset();  // the CPU Simulation's (a WindowSolver's host too), then the solver's
                if (m_app.m_windowSolver) m_app.m_resetWanted = true;
                return true;
            case 'm': m_app.toggleSurface(); return true;
            case 'g': m_app.toggleRoughnessColours(); return true;
            case 'w': m_app.toggleFootprint(); return true;
            case 'h': m_app.toggleHelp(); return true;
            case 'f': m_app.focusOnWater(); return true;
            case 'd': m_app.homeCamera(); return true;
            case 'c': {
                char name[64];
                std::snprintf(name, sizeof(name), "gisfluid-screenshot-%03d.png", ++m_app.m_screenshotCount);
                const std::string path = std::filesystem::absolute(name).string();
                m_app.requestScreenshot(path);
                m_app.m_hud->setMessage("screenshot " + path);
                return true;
            }
            case 'v': m_app.toggleRecording(); return true;
            case 'o': m_app.saveOutputs(); return true;
            case 'u':
                if (m_app.m_fluid) m_app.m_hud->setWaterLegend(m_app.m_fluid->toggleWaterColour() == WaterColour::Speed);
                if (m_app.m_gpuFluid) m_app.m_hud->setWaterLegend(m_app.m_gpuFluid->toggleWaterColour() == WaterColour::Speed);
                return true;
            case ']': m_app.changeRate(2.0); return true;
            case '[': m_app.changeRate(0.5); return true;
            case ',': case '<':
                if (m_app.m_picker) m_app.m_picker->scaleDischarge(0.5);
                return true;
            case '.': case '>':
                if (m_app.m_picker) m_app.m_picker->scaleDischarge(2.0);
                return true;
            case '+': case '=': case osgGA::GUIEventAdapter::KEY_KP_Add:
                m_app.setVerticalScale(m_app.verticalScale() * 1.25); return true;
            case '-': case '_': case osgGA::GUIEventAdapter::KEY_KP_Subtract:
                m_app.setVerticalScale(m_app.verticalScale() / 1.25); return true;
            default: return false;
        }
    }

private:
    ViewerApp& m_app;
};

ViewerApp::ViewerApp(Simulation& sim, const ViewerSettings& settings)
    : m_depthRamp(sim.particleRadius(), settings.depthMax),
      m_sim(sim),
      m_settings(settings),
      m_verticalScale(settings.verticalScale > 0 ? settings.verticalScale : 1.0) {
    if (m_settings.width < 16 || m_settings.height < 16) throw InputError("viewer: image too small");
    m_viewer = new osgViewer::Viewer;
    m_viewer->setThreadingModel(osgViewer::Viewer::SingleThreaded);
    m_viewer->setKeyEventSetsDone(m_settings.offscreen ? 0 : osgGA::GUIEventAdapter::KEY_Escape);
    const double aspect = double(m_settings.width) / double(m_settings.height);
    if (m_settings.offscreen) {
        m_offscreen = std::make_unique<OffscreenContext>(
            m_settings.width, m_settings.height,
            m_settings.offscreenEgl ? OffscreenContext::Kind::Egl : OffscreenContext::Kind::OsMesa,
            m_settings.offscreenHardwareOnly);
        if (m_offscreen->forwarding().active() && !m_settings.quiet)
            std::fprintf(stderr, "gisfluid: OSG's GL calls forwarded to the %s drawing context (%s): %s\n",
                         m_offscreen->kind(), m_offscreen->renderer().c_str(), m_offscreen->forwarding().how().c_str());
        m_viewer->setUpViewerAsEmbeddedInWindow(0, 0, m_settings.width, m_settings.height);
        if (m_offscreen->defaultFbo()) {
            // EGL: no window system framebuffer; OSG draws into the context's FBO (bound by
            // makeCurrent) and binds it where it would bind framebuffer 0
            osg::Camera* cam = m_viewer->getCamera();
            cam->getGraphicsContext()->setDefaultFboId(m_offscreen->defaultFbo());
            cam->setDrawBuffer(GL_COLOR_ATTACHMENT0_EXT);
            cam->setReadBuffer(GL_COLOR_ATTACHMENT0_EXT);
        }
    } else {
        osg::ref_ptr<osg::GraphicsContext::Traits> traits = new osg::GraphicsContext::Traits;
        traits->readDISPLAY();
        traits->setUndefinedScreenDetailsToDefaultScreen();
        traits->x = 0;
        traits->y = 0;
        traits->width = m_settings.width;
        traits->height = m_settings.height;
        traits->windowDecoration = true;
        traits->doubleBuffer = true;
        traits->windowName = m_settings.title;
        traits->depth = 24;
        osg::ref_ptr<osg::GraphicsContext> gc = osg::GraphicsContext::createGraphicsContext(traits.get());
        if (!gc) throw std::runtime_error("cannot open a window on display " +
                                          std::string(std::getenv("DISPLAY") ? std::getenv("DISPLAY") : "(none)"));
        osg::Camera* cam = m_viewer->getCamera();
        cam->setGraphicsContext(gc.get());
        cam->setViewport(new osg::Viewport(0, 0, traits->width, traits->height));
        cam->setDrawBuffer(GL_BACK);
        cam->setReadBuffer(GL_BACK);
    }
    osg::Camera* cam = m_viewer->getCamera();
    cam->setProjectionMatrixAsPerspective(30.0, aspect, 1.0, 10000.0);
    cam->setClearColor(osg::Vec4(0.55f, 0.62f, 0.70f, 1.f));
    // a pool narrower than a pixel still shows, as its far level's dot (FluidNode): OSG's
    // small-feature culling would leave out whatever projects under 2 px
    cam->setCullingMode(cam->getCullingMode() & ~osg::CullSettings::SMALL_FEATURE_CULLING);
    m_capture = new CaptureCallback;
    cam->setFinalDrawCallback(m_capture.get());
    m_runner = std::make_unique<SimulationRunner>(m_sim, m_settings.frameDt);
    buildGraph();
    m_viewer->setSceneData(m_root.get());
    m_viewer->addEventHandler(m_picker.get());
    m_viewer->addEventHandler(new KeyHandler(*this));
    setUpCamera();
}

ViewerApp::~ViewerApp() {
    if (m_runner) m_runner->stop();
    if (m_capture) m_capture->recorder = nullptr;
    m_recorder.reset();  // unfinished (an error on the way): its partial video is removed
    if (m_offscreen) m_offscreen->makeCurrent();  // a GPU solver's context may be current (GpuWater.h)
    if (m_viewer) {
        m_viewer->setSceneData(nullptr);
        m_viewer = nullptr;  // the viewer releases its GL objects while the OSMesa context lives
    }
    m_forwardCallback = nullptr;
    m_windowForward.reset();  // after the viewer: its GL objects went through the table
    m_offscreen.reset();
}

void ViewerApp::buildGraph() {
    m_root = new osg::Group;
    m_root->setName("gisfluid");
    m_world = new osg::MatrixTransform(worldToOsg(m_verticalScale));
    m_world->setName("world frame -> OSG (x, -z, s y)");
    m_root->addChild(m_world.get());
    if (const Heightfield* t = m_sim.terrain()) {
        // nodes without a roughness map value show the scene's n (the law's k_s read back)
        m_terrain = new TerrainNode(*t, float(stricklerManningN(m_sim.config().contact.bed.roughness)));
        m_terrain->setVerticalScale(float(m_verticalScale));
        m_terrain->setRoughnessShown(m_settings.roughnessColours);
        if (m_settings.imagery) {
            m_terrain->setImagery(*m_settings.imagery);
            m_terrain->setImageryShown(m_settings.imageryColours);
        }
        m_terrain->setSeaLevel(m_settings.seaLevel);
        m_world->addChild(m_terrain.get());
    } else if (m_sim.config().box.enabled) {
        m_world->addChild(tankNode(m_sim.config().box).get());
    }
    if (m_settings.gpuWater && m_settings.surface != SurfaceMode::None) {
        m_gpuFluid = new GpuFluidNode(m_sim.particleRadius(), m_settings.surface, m_settings.waterColour);
        m_gpuFluid->setViewportHeight(float(m_settings.height));
        m_world->addChild(m_gpuFluid.get());
    } else if (m_settings.surface != SurfaceMode::None) {
        m_fluid = new FluidNode(m_sim, m_settings.surface);
        if (m_settings.waterColour != m_fluid->waterColour()) m_fluid->toggleWaterColour();
        m_fluid->setViewportHeight(float(m_settings.height));
        m_world->addChild(m_fluid.get());
        // the surface is built where the snapshot is taken, only while the mesh is shown
        const MarchingCubesSettings mc = surfaceSettings(m_sim, m_settings.isoFraction, m_settings.cellSize, m_settings.surfaceKernel);
        m_runner->setSurface(&mc);
        m_runner->setMeshWanted(m_settings.surface == SurfaceMode::Mesh);
    }
    m_markers = new SourceMarkers(m_sim);
    if (!m_settings.gauges.empty()) m_markers->setGauges(m_settings.gauges);
    m_world->addChild(m_markers.get());
    m_simCallback = new SimulationCallback(*m_runner, m_fluid.get(), m_markers.get());
    m_simCallback->setSnapshotListener([this](const SimulationSnapshot& s) { showFootprintOf(s); });
    if (m_settings.footprint && m_terrain && !m_settings.gpuWater) {
        m_runner->setFootprintWanted();
        m_terrain->setFootprintShown(true);
    }
    m_root->setUpdateCallback(m_simCallback.get());
    m_picker = new PickHandler(*m_runner, m_settings.defaultDischarge);
    m_hud = new Hud(m_sim, m_picker.get(), m_settings.width, m_settings.height);
    if (m_settings.gaugeReadout) m_hud->setReadout(m_settings.gaugeReadout);
    m_hud->setUpdateCallback(new HudUpdater(*this));
    m_hud->setWaterLegend(m_settings.waterColour == WaterColour::Speed);
    applyDepthRamp();
    m_root->addChild(m_hud.get());
}

float ViewerApp::depthRampTop() const { return m_depthRamp.top(); }

void ViewerApp::applyDepthRamp() {
    const float top = depthRampTop();
    if (m_fluid) m_fluid->setDepthRampMax(top);
    if (m_gpuFluid) m_gpuFluid->setDepthRampMax(top);
    if (m_hud) m_hud->setDepthRampMax(top);
    if (m_simCallback && m_simCallback->shown()) showFootprintOf(*m_simCallback->shown());
}

void ViewerApp::updateDepthRamp() {
    const auto& shown = m_simCallback->shown();
    if (shown && shown->frame < m_rampFrame) {  // a reset: the water is gone, the ramp starts again
        m_depthRamp.reset();
        m_footprintDeepest = 0.f;
        applyDepthRamp();
    }
    if (shown) m_rampFrame = shown->frame;
    const float surface = std::max(m_fluid ? m_fluid->deepestShown() : 0.f, m_gpuFluid ? m_gpuFluid->deepestShown() : 0.f);
    if (m_depthRamp.see(std::max(surface, m_footprintDeepest))) applyDepthRamp();
}

void ViewerApp::setUpCamera() {
    // The wheel as in QGIS, Google Earth and osgEarth: wheel up (X button 4) zooms in, towards
    // the point under the cursor (the centre where it is off the terrain), wheel down zooms out.
    // OSG's orbit manipulators do the opposite with a positive factor (zoomModel(+f) on
    // SCROLL_UP); a negative factor turns both round and makes "up" the forward movement that
    // SET_CENTER_ON_WHEEL_FORWARD_MOVEMENT re-centres on.
    osg::ref_ptr<osgGA::TerrainManipulator> manip = new osgGA::TerrainManipulator(
        osgGA::StandardManipulator::DEFAULT_SETTINGS | osgGA::StandardManipulator::SET_CENTER_ON_WHEEL_FORWARD_MOVEMENT);
    manip->setWheelZoomFactor(-kWheelZoomStep);
    manip->setAutoComputeHomePosition(false);
    manip->setNode(m_world.get());
    m_viewer->setCameraManipulator(manip.get(), false);
    homeCamera();
}

void ViewerApp::homeCamera() {
    osgGA::CameraManipulator* manip = m_viewer->getCameraManipulator();
    osg::Vec3d centre(0, 0, 0);
    double radius = 10.0;
    // From the south, 50 degrees above the horizon.
    const double elev = osg::DegreesToRadians(50.0);
    const osg::Vec3d back(0.0, -std::cos(elev), std::sin(elev));  // from the centre to the eye
    const Heightfield* t = m_sim.terrain();
    if (t) {
        const double ex = t->extentX(), ez = t->extentZ();
        const double lo = double(t->minHeight()) * m_verticalScale, hi = double(t->maxHeight()) * m_verticalScale;
        centre.set(0.5 * ex, -0.5 * ez, 0.5 * (lo + hi));
        radius = 0.5 * std::sqrt(ex * ex + ez * ez);
        const std::vector<Emitter> sources = currentSources();
        if (m_settings.view == HomeView::Sources && !sources.empty()) {
            // Centred on the sources, near enough that the water reads, far enough for context.
            double sx = 0, sz = 0, sy = 0;
            for (const Emitter& e : sources) {
                float g = 0.5f * (t->minHeight() + t->maxHeight());
                t->sample(e.x, e.z, g);
                sx += e.x;
                sz += e.z;
                sy += g;
            }
            const double n = double(sources.size());
            sx /= n; sz /= n; sy /= n;
            double spread = 0.0, inlet = 0.0;
            const double s = 2.0 * double(m_sim.particleRadius());
            for (const Emitter& e : sources) {
                spread = std::max(spread, std::hypot(e.x - sx, e.z - sz));
                // the inlet's half-width: its disc, or half its square nozzle
                inlet = std::max(inlet, e.radius > 0.f ? double(e.radius) : 0.5 * double(e.nozzle) * s);
            }
            centre.set(sx, -sz, sy * m_verticalScale);
            // The water's own scale, not the DEM's: a dozen inlet radii (a DEM cell's disc:
            // 120 m on the 10 m volcano, 1.1 km on the 90 m Jacksboro DEM, the stretch its first
            // minutes run down) or 50 particle diameters, whichever is more, and the sources'
            // spread. A fraction of the DEM would put a 30 km DEM's source kilometres away,
            // its water a few pixels wide.
            radius = std::min(radius, std::max({1.5 * spread, 12.0 * inlet, 50.0 * s}));
        } else {
            // The whole DEM (its sources lie on it)
            fitBoxInView(osg::Vec3d(0.0, -ez, lo), osg::Vec3d(ex, 0.0, hi));
            return;
        }
    } else if (const WallBox& box = m_sim.config().box; box.enabled) {
        // No terrain: the tank is the scene (a validation box, a dam break). The world's bound
        // before the first frame is not the water's, so the tank's walls frame the view.
        fitBoxInView(osg::Vec3d(box.min[0], -box.max[2], box.min[1] * m_verticalScale),
                     osg::Vec3d(box.max[0], -box.min[2], box.max[1] * m_verticalScale));
        return;
    } else {
        const osg::BoundingSphere bs = m_world->getBound();
        if (bs.valid()) { centre = bs.center(); radius = bs.radius(); }
    }
    // Far enough to hold the circle of `radius`.
    const double dist = 2.5 * radius;
    const osg::Vec3d eye = centre + back * dist;
    manip->setHomePosition(eye, centre, osg::Vec3d(0, 0, 1));
    manip->home(0.0);
}

void ViewerApp::fitBoxInView(const osg::Vec3d& lo, const osg::Vec3d& hi) {
    // From the south, 50 degrees above the horizon, the eye just far enough back that all eight
    // corners of the box fall inside the frustum, with a 5 % margin. A circle of the box's radius
    // at 2.5 radii cut off the near and far edges at 30 degrees of fovy.
    const double elev = osg::DegreesToRadians(50.0);
    const osg::Vec3d back(0.0, -std::cos(elev), std::sin(elev));  // from the centre to the eye
    const osg::Vec3d centre = (lo + hi) * 0.5;
    double fovy = 30.0, aspect = double(m_settings.width) / double(m_settings.height), zn, zf;
    m_viewer->getCamera()->getProjectionMatrixAsPerspective(fovy, aspect, zn, zf);
    const double ty = std::tan(0.5 * osg::DegreesToRadians(fovy)), tx = ty * aspect;
    const osg::Vec3d fwd = -back, right(1, 0, 0), up(0.0, std::sin(elev), std::cos(elev));
    double dist = 0.0;
    for (int k = 0; k < 8; ++k) {
        const osg::Vec3d c((k & 1) ? hi.x() : lo.x(), (k & 2) ? hi.y() : lo.y(), (k & 4) ? hi.z() : lo.z());
        const osg::Vec3d d = c - centre;
        const double w = d * fwd;
        dist = std::max(dist, std::abs(d * right) / (0.95 * tx) - w);
        dist = std::max(dist, std::abs(d * up) / (0.95 * ty) - w);
    }
    const osg::Vec3d eye = centre + back * std::max(dist, 1.0);
    osgGA::CameraManipulator* manip = m_viewer->getCameraManipulator();
    manip->setHomePosition(eye, centre, osg::Vec3d(0, 0, 1));
    manip->home(0.0);
}

std::vector<Emitter> ViewerApp::currentSources() const {
    // the solver's thread owns the simulation while it runs: read its last snapshot then
    if (m_runner && m_runner->running()) {
        if (const auto s = m_runner->latest()) return s->sources;
        return {};
    }
    return m_sim.sources();
}

bool ViewerApp::focusOnWater() {
    if (m_windowSolver) {
        // the water is the solver's (fluid.device gpu), not the CPU Simulation's snapshots
        std::vector<float> x, y, z;
        return m_windowSolver->waterSample(x, y, z) && focusOn(x, y, z);
    }
    if (!m_runner->running()) m_runner->publishNow();
    const std::shared_ptr<const SimulationSnapshot> snap = m_runner->latest();
    if (!snap || snap->size() == 0) return false;
    return focusOn(snap->x, snap->y, snap->z);
}

bool ViewerApp::focusOn(const std::vector<float>& x, const std::vector<float>& y, const std::vector<float>& z) {
    if (x.empty() || y.size() != x.size() || z.size() != x.size()) return false;
    // Centred on the median particle; sized by the 10th..90th percentiles along x and z, so a
    // few splashed or trickling particles do not move or widen the view.
    auto pct = [](const std::vector<float>& v, double q) {
        std::vector<float> c(v.begin(), v.end());
        const std::size_t k = std::min(c.size() - 1, std::size_t(q * double(c.size())));
        std::nth_element(c.begin(), c.begin() + std::ptrdiff_t(k), c.end());
        return double(c[k]);
    };
    const osg::Vec3d centre(pct(x, 0.5), -pct(z, 0.5), pct(y, 0.5) * m_verticalScale);
    double radius = 0.5 * std::hypot(pct(x, 0.9) - pct(x, 0.1), pct(z, 0.9) - pct(z, 0.1));
    // At least 15 DEM cells (closer, the terrain is a blur) and never more than the whole DEM.
    double minRadius = 60.0 * double(m_sim.particleRadius());
    double maxRadius = 1e30;
    if (const Heightfield* t = m_sim.terrain()) {
        minRadius = std::max(minRadius, 15.0 * double(std::max(t->dx(), t->dz())));
        maxRadius = 0.5 * std::hypot(t->extentX(), t->extentZ());
    }
    radius = std::min(std::max(1.5 * radius, minRadius), maxRadius);
    const double elev = osg::DegreesToRadians(50.0);
    const osg::Vec3d eye = centre + osg::Vec3d(0.0, -std::cos(elev), std::sin(elev)) * (2.5 * radius);
    m_viewer->getCameraManipulator()->setHomePosition(eye, centre, osg::Vec3d(0, 0, 1));
    m_viewer->getCameraManipulator()->home(0.0);
    return true;
}

void ViewerApp::setVerticalScale(double s) {
    m_verticalScale = std::clamp(s, 0.05, 100.0);
    m_world->setMatrix(worldToOsg(m_verticalScale));
    if (m_terrain) m_terrain->setVerticalScale(float(m_verticalScale));
}

void ViewerApp::toggleRoughnessColours() {
    if (!m_terrain) return;
    // elevation -> roughness -> imagery (when loaded) -> elevation
    if (m_terrain->imageryShown()) {
        m_terrain->setImageryShown(false);
        return;
    }
    if (m_terrain->roughnessShown() && m_terrain->hasImagery()) {
        m_terrain->setRoughnessShown(false);
        m_terrain->setImageryShown(true);
        return;
    }
    m_terrain->setRoughnessShown(!m_terrain->roughnessShown());
    if (m_terrain->roughnessShown() && !m_sim.config().contact.bed.enabled)
        std::fprintf(stderr, "gisfluid: the bed friction is off (terrain.bed_friction none, or fluid.method "
                             "paper): the roughness shown does not act\n");
}

void ViewerApp::toggleFootprint() {
    if (!m_terrain) {
        say("w: no terrain, no footprint");
        return;
    }
    if (m_settings.gpuWater) {
        say("w: the footprint needs the particles on the CPU (fluid.device cpu)");
        return;
    }
    const bool first = !m_runner->footprintWanted();
    m_runner->setFootprintWanted();
    m_terrain->setFootprintShown(!m_terrain->footprintShown());
    if (m_terrain->footprintShown())
        say(first ? "footprint: where the water goes from now on, its largest depth (w hides it)"
                  : "footprint shown: where the water has been, its largest depth");
    if (m_simCallback->shown()) showFootprintOf(*m_simCallback->shown());
}

void ViewerApp::showFootprintOf(const SimulationSnapshot& s) {
    if (!m_terrain || !s.hasFootprint || !m_terrain->footprintShown()) return;
    m_footprintDeepest = s.footprint.deepest;
    m_terrain->setFootprint(s.footprint, depthRampTop());
}

void ViewerApp::saveOutputs() {
    if (!m_settings.saveOutputs) {
        m_hud->setMessage("nothing to save: GIS outputs need a DEM");
        return;
    }
    m_hud->setMessage("saving the GIS outputs ...");
    m_runner->post([this](Simulation& sim) {
        std::string text;
        try {
            text = m_settings.saveOutputs(sim);
        } catch (const std::exception& e) {
            text = std::string("not saved: ") + e.what();
        }
        std::lock_guard<std::mutex> lock(m_saveMutex);
        m_saveMessage = text;
    });
}

void ViewerApp::toggleSurface() {
    if (m_gpuFluid) {
        say(std::string("m: the gpu device draws the water as render.surface says (") + surfaceModeName(m_gpuFluid->shown()) +
            ") for the whole run");
        return;
    }
    if (!m_fluid) {
        std::fprintf(stderr, "gisfluid: render.surface is none: no water is drawn\n");
        return;
    }
    m_fluid->toggle();
    m_runner->setMeshWanted(m_fluid->shown() == SurfaceMode::Mesh);
    if (m_runner->running()) m_runner->post([](Simulation&) {});  // a snapshot with the surface now, paused too
}

void ViewerApp::toggleHelp() { m_hud->toggleHelp(); }

void ViewerApp::requestScreenshot(const std::string& path) { m_capture->pendingPath = path; }

void ViewerApp::say(const std::string& text) {
    if (!m_settings.quiet) std::fprintf(stderr, "gisfluid: %s\n", text.c_str());
    if (m_hud && !m_offscreen) m_hud->setMessage(text);  // off-screen it would be in every recorded frame
}

void ViewerApp::startRecording(const std::string& dir, const std::string& video, long every, double fps) {
    if (m_recorder) stopRecording();
    m_recordingKeyFolder = false;  // a folder named on the command line stays, frames or none
    const int w = m_offscreen ? m_settings.width : m_capture->width > 0 ? m_capture->width : m_settings.width;
    const int h = m_offscreen ? m_settings.height : m_capture->height > 0 ? m_capture->height : m_settings.height;
    m_recorder = std::make_unique<FrameRecorder>(dir, video, w, h, fps);
    m_capture->recorder = m_offscreen ? nullptr : m_recorder.get();
    m_capture->every = std::max(1L, every);
    m_capture->drawn = 0;
    // The cpu window draws as often as it can, the simulation at its own pace: at most the
    // video's rate of drawn frames a second are kept. The gpu window draws one simulated frame
    // a drawn frame (each is kept, as off-screen).
    m_capture->recordFps = (m_offscreen || m_windowSolver) ? 0.0 : fps;
    m_capture->recordStart = std::chrono::steady_clock::now();
    m_capture->recordDue = 0.0;
    m_capture->recordFailed = false;
    std::string where;
    if (!m_recorder->dir().empty()) where = m_recorder->dir() + "/";
    if (!video.empty()) where += (where.empty() ? "" : " and ") + std::filesystem::absolute(video).string();
    say("recording to " + where + (m_offscreen ? "" : " (v stops)"));
}

void ViewerApp::stopRecording() {
    if (!m_recorder) return;
    m_capture->recorder = nullptr;
    std::unique_ptr<FrameRecorder> r = std::move(m_recorder);
    r->finish();  // throws when the video failed; r's destructor removes the partial then
    std::string where = r->dir().empty() ? std::string() : r->dir() + "/";
    if (!r->video().empty())
        where += (where.empty() ? "" : " and ") + std::filesystem::absolute(r->video()).string() + " (" + r->codec() + ")";
    if (r->frames() == 0 && m_recordingKeyFolder && r->video().empty()) {
        // v pressed twice within a frame (or while nothing was drawn): no empty folder is left
        // behind to be mistaken for a recording
        std::error_code ec;
        std::filesystem::remove(r->dir(), ec);  // only ever an empty folder
        say("recorded no frame; " + std::filesystem::absolute(r->dir()).string() + " is removed");
        return;
    }
    say("recorded " + std::to_string(r->frames()) + " frames to " + where);
}

void ViewerApp::recordFrame() {
    if (m_recorder && m_offscreen) m_recorder->addFrame(m_offscreen->pixels(), m_settings.width, m_settings.height);
}

void ViewerApp::toggleRecording() {
    try {
        if (m_recorder) {
            stopRecording();
            return;
        }
        for (int k = 1; k < 1000; ++k) {
            char name[40];
            std::snprintf(name, sizeof name, "gisfluid-record-%03d", k);
            std::error_code ec;
            if (std::filesystem::exists(name, ec)) continue;
            startRecording(name, "", 1, kWindowFramesPerSecond);
            m_recordingKeyFolder = true;
            return;
        }
        say("recording: ./gisfluid-record-001 .. 999 all exist; nothing recorded");
    } catch (const std::exception& e) {
        m_capture->recorder = nullptr;
        m_recorder.reset();
        say(std::string("recording: ") + e.what());
    }
}

void ViewerApp::changeRate(double factor) {
    if (m_windowSolver) {
        say("[ ]: the gpu device advances one frame a drawn frame (no target rate)");
        return;
    }
    double rate = m_runner->targetRate();
    if (rate <= 0.0) {
        // from the display's pace: the rate the simulation runs at now (a frame a drawn frame)
        const auto snap = m_runner->latest();
        rate = snap && snap->simRate > 0.0 ? snap->simRate : m_settings.frameDt * 60.0;
    }
    rate = std::clamp(rate * factor, 1e-3, 1e4);
    m_runner->setTargetRate(rate);
    m_hud->setTargetRate(rate);
    char text[96];
    std::snprintf(text, sizeof text, "target %.3g simulated s per wall s ([ slower, ] faster)", rate);
    say(text);
}

void ViewerApp::refreshHud() {
    updateDepthRamp();
    m_hud->setFootprintLegend(m_terrain && m_terrain->footprintShown());
    m_hud->setWaterLegendShown((m_fluid && m_fluid->shown() == SurfaceMode::Mesh && m_fluid->triangles() > 0) ||
                               (m_gpuFluid && m_gpuFluid->shown() == SurfaceMode::Mesh && m_gpuFluid->triangles() > 0));
    {
        std::lock_guard<std::mutex> lock(m_saveMutex);
        if (!m_saveMessage.empty()) {
            std::fprintf(stderr, "gisfluid: %s\n", m_saveMessage.c_str());
            m_hud->setMessage(m_saveMessage);
            m_saveMessage.clear();
        }
    }
    // The map aids from the manipulator's camera of this frame (the viewer copies it into the
    // camera only after the update traversal, in which this runs).
    if (auto* orbit = dynamic_cast<osgGA::OrbitManipulator*>(m_viewer->getCameraManipulator())) {
        MapView mv;
        mv.view = orbit->getInverseMatrix();
        mv.projection = m_viewer->getCamera()->getProjectionMatrix();
        mv.centre = orbit->getCenter();
        mv.distance = orbit->getDistance();
        m_hud->updateMapAids(mv, m_terrain && m_terrain->roughnessShown() && !m_terrain->imageryShown(),
                             m_terrain && m_terrain->imageryShown());
    }
    const char* shown = m_fluid      ? surfaceModeName(m_fluid->shown())
                        : m_gpuFluid ? surfaceModeName(m_gpuFluid->shown())
                                     : "none";
    m_hud->refresh(m_gpuShown ? m_gpuShown.get() : m_simCallback->shown().get(), m_fps, m_lastRenderMs, shown, m_simCallback->paused(),
                   m_verticalScale, m_terrain && m_terrain->roughnessShown() && !m_terrain->imageryShown());
}

double ViewerApp::timedFrame() {
    const double cb0 = m_simCallback->callbackMs();
    const auto t0 = std::chrono::steady_clock::now();
    m_viewer->frame();  // the update traversal advances the simulation, then refreshes the HUD
    if (m_offscreen) m_offscreen->finish();
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    const double renderMs = std::max(0.0, ms - (m_simCallback->callbackMs() - cb0));
    if (m_runner->running())
        m_renderMsPending += renderMs;  // the simulation's counters are the solver thread's now
    else
        m_sim.stageMs().render += renderMs;
    m_lastRenderMs = renderMs;
    ++m_framesDrawn;
    const double now = m_viewer->getFrameStamp()->getReferenceTime();
    if (m_lastFrameTime >= 0.0 && now > m_lastFrameTime) {
        const double inst = 1.0 / (now - m_lastFrameTime);
        m_fps = m_fps < 0 ? inst : 0.9 * m_fps + 0.1 * inst;
    }
    m_lastFrameTime = now;
    return ms;
}

void ViewerApp::renderFrame() {
    if (!m_offscreen) throw std::logic_error("renderFrame: not off-screen");
    m_offscreen->makeCurrent();
    timedFrame();
    if (m_terrain && m_terrain->paged()) {
        // An image is one frame: let the pager bring the tiles this view needs first (it works
        // on its own threads, a frame at a time), up to a bound.
        osgDB::DatabasePager* pager = m_viewer->getDatabasePager();
        for (int i = 0; i < 400 && pager && (pager->getRequestsInProgress() || pager->requiresUpdateSceneGraph()); ++i) {
            std::this_thread::sleep_for(std::chrono::milliseconds(10));
            timedFrame();
        }
    }
}

void ViewerApp::setGpuWater(const GpuWaterBuffers& buffers, const osg::BoundingBox& box, double time, long frame,
                            const SimulationCounters& counters, const std::vector<Emitter>& sources,
                            const StageTimes& stageMs) {
    if (m_gpuFluid) m_gpuFluid->setBuffers(buffers, box);
    auto shown = std::make_shared<SimulationSnapshot>();
    shown->time = time;
    shown->frame = frame;
    shown->steps = counters.steps;
    shown->counters = counters;
    shown->sources = sources;  // the Hud's count: the GPU run's host's sources, not the idle CPU snapshot's
    shown->stageMs = stageMs;  // the GPU's run so far (GpuProfiler), or zero where its passes are not timed
    m_gpuShown = shown;
    m_hud->showParticleCount(buffers.count);
}

void ViewerApp::setDeviceLabel(const std::string& label) { m_hud->setDevice(label); }
void ViewerApp::setStageTimesUntimed(const char* why) { m_hud->setStageTimesUntimed(why); }

void ViewerApp::setWindowSolver(WindowSolver* solver) {
    m_windowSolver = solver;
    m_simCallback->setAutoAdvance(solver == nullptr);
    if (solver)
        m_simCallback->setExternalUpdate([this] { updateWindowSolver(); });
    else
        m_simCallback->setExternalUpdate(nullptr);
}

void ViewerApp::updateWindowSolver() {
    // p pauses (the runner's flag, which the Hud shows), n one frame while paused, r a reset
    const bool reset = m_resetWanted;
    bool advance = !m_windowSolver->finished() && (m_stepWanted || !m_simCallback->paused());
    m_resetWanted = m_stepWanted = false;
    const bool first = !m_gpuShown;
    m_windowSolver->update(*this, reset, advance);
    // Without terrain the start view is the scene's bound, which holds the GPU water's box only
    // once the solver has handed it over (its positions are not on the CPU)
    if (first && m_gpuShown && !m_sim.terrain()) homeCamera();
}

void ViewerApp::click(int px, int py) {
    if (m_framesDrawn == 0) renderFrame();  // the camera is set by the first frame
    pushClick(px, py);
    m_viewer->eventTraversal();
    // synchronous: the source the click placed is in the simulation now, as before any frame
    if (!m_runner->running()) m_runner->publishNow();
}

void ViewerApp::pushClick(int px, int py) {
    osgGA::EventQueue* q = m_viewer->getEventQueue();
    q->getCurrentEventState()->setMouseYOrientation(osgGA::GUIEventAdapter::Y_INCREASING_DOWNWARDS);
    q->setMouseInputRange(0.f, 0.f, float(m_settings.width), float(m_settings.height));
    // Time-stamped at the last frame so that the next event traversal takes them.
    const double t = m_viewer->getFrameStamp()->getReferenceTime();
    q->mouseMotion(float(px), float(py), t);
    q->mouseButtonPress(float(px), float(py), 1, t);
    q->mouseButtonRelease(float(px), float(py), 1, t);
}

void ViewerApp::writeScreenshot(const std::string& path) {
    if (m_offscreen) {
        writePng(path, m_offscreen->pixels(), m_settings.width, m_settings.height, true);
    } else {
        if (!m_capture->haveFrame) throw InputError("--screenshot " + path + ": no frame was drawn");
        writePng(path, m_capture->pixels.data(), m_capture->width, m_capture->height, true);
    }
}

void ViewerApp::forwardWindowGl() {
    // OSG's direct gl* calls are libOSMesa's, dispatched through libglapi: on Mesa's GLX they reach
    // the window's context, on another vendor's (NVIDIA's) they reach none unless forwarded.
    osg::GraphicsContext* gc = m_viewer->getCamera()->getGraphicsContext();
    if (!gc || !gc->makeCurrent()) return;  // SingleThreaded: this thread draws, the context stays current
    if (!m_windowForward) m_windowForward = std::make_unique<GlForwarding>();
    switch (m_windowForward->install(glxProcAddress, "glXGetProcAddressARB", glForwardingForced())) {
        case GlForwarding::Outcome::NotNeeded: return;
        case GlForwarding::Outcome::Forwarded:
            if (!m_settings.quiet)
                std::fprintf(stderr, "gisfluid: OSG's GL calls forwarded to the window's context (%s): %s\n",
                             m_windowForward->renderer().c_str(), m_windowForward->how().c_str());
            if (!m_forwardCallback) {
                m_forwardCallback = new ForwardingCallback(*m_windowForward, true, m_forwardCounts);
                m_viewer->getCamera()->setInitialDrawCallback(m_forwardCallback.get());
                m_viewer->getCamera()->setPostDrawCallback(new ForwardingCallback(*m_windowForward, false, m_forwardCounts));
            }
            return;
        case GlForwarding::Outcome::Impossible: {
            const std::string text = "OSG's GL calls do not reach this window's context (" +
                                     m_windowForward->renderer() + "): " + m_windowForward->reason();
            std::fprintf(stderr, "gisfluid: %s\n", text.c_str());
            m_hud->setMessage(text);
            return;
        }
    }
}

long ViewerApp::runWindow(long maxFrames, double maxSimSeconds, const std::string& screenshotPath) {
    if (m_offscreen) throw std::logic_error("runWindow: off-screen");
    m_capture->keepLast = !screenshotPath.empty();
    m_viewer->realize();
    if (!m_viewer->isRealized()) throw std::runtime_error("cannot open the viewer window");
    forwardWindowGl();
    if (m_windowSolver) {
        // fluid.device gpu: the solver's context shares the window's objects (WindowSolver);
        // it is advanced in the update traversal, its limits its own (the app's)
        m_windowSolver->windowOpened(windowGlContext(m_viewer->getCamera()->getGraphicsContext()));
    } else {
        // The solver on its own thread: the window draws at display rate whatever a step costs,
        // and the simulation runs at the scene's pace, kWindowFramesPerSecond of its frames a
        // wall second, whatever the display's rate (one frame a drawn frame ran a 60 Hz display
        // at twice the pace of a 30 Hz one, and llvmpipe's 17 FPS behind real time with the
        // solver idle): a scene of frame_dt 1/30 s, a bare DEM's, runs in real time.
        if (m_runner->targetRate() <= 0.0) {
            const double pace = kWindowFramesPerSecond * m_settings.frameDt;
            m_runner->setTargetRate(pace);
            m_hud->setTargetRate(pace);
        }
        m_runner->setLimits(maxFrames, maxSimSeconds);
        m_runner->start();
    }
    const auto t0 = std::chrono::steady_clock::now();
    long frames = 0;
    while (!m_viewer->done()) {
        if (m_settings.stop && m_settings.stop->load()) break;  // Ctrl-C: the results are kept
        if (m_windowSolver && m_windowSolver->finished()) break;  // the frame that reached it is drawn
        if (m_runner->finished()) {
            // --frames / --seconds reached: draw the last snapshot once, then end
            const auto last = m_runner->latest();
            if (last && last->frame >= m_runner->framesAdvanced()) {
                timedFrame();
                ++frames;
                break;
            }
        }
        const auto f0 = std::chrono::steady_clock::now();
        timedFrame();
        ++frames;
        if (m_capture->recordFailed) {
            m_capture->recordFailed = false;
            m_capture->recorder = nullptr;
            m_recorder.reset();
            say("recording stopped");
        }
        if (frames == 1) m_firstFrameAt = std::chrono::steady_clock::now();
        // at most 60 frames a second: a cheap scene leaves the cores to the solver
        const auto spent = std::chrono::steady_clock::now() - f0;
        if (spent < std::chrono::microseconds(16667)) std::this_thread::sleep_for(std::chrono::microseconds(16667) - spent);
        if (frames == 1 && m_pendingClick) {
            m_pendingClick = false;
            pushClick(m_clickX, m_clickY);  // handled by the next frame's event traversal
        }
    }
    // the window's time ends with its last frame, before the wait for the solver's frame in
    // flight (seconds at 100k particles), which would count as frames not drawn
    m_windowSeconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    // closed (Esc, the window's close button, Ctrl-C): the frame in flight ends at its next whole
    // step, as Ctrl-C ends it, so the window does not stay up, frozen, for the rest of a frame
    // that takes seconds; with the limits reached there is none in flight
    m_runner->stopNow();
    m_sim.stageMs().render += m_renderMsPending;
    m_renderMsPending = 0.0;
    m_windowFrames = frames;
    if (m_forwardCallback && !m_settings.quiet)
        std::fprintf(stderr, "gisfluid: GL forwarding: %ld draws; the table was set again at the start of %ld, "
                             "and was still set at the end of %ld\n",
                     m_forwardCounts[0], m_forwardCounts[1], m_forwardCounts[2]);
    if (!screenshotPath.empty()) writeScreenshot(screenshotPath);
    return frames;
}

}  // namespace gisfluid::viewer
