#pragma once
/// @file ViewerApp.h
/// The viewer put together: the scene graph (terrain, fluid, source marks under the
/// world-to-OSG transform, see SceneFrame.h; the Hud beside it), the simulation callback, the
/// pick and key handlers, and a camera (osgGA::TerrainManipulator) homed on the DEM. The same
/// graph is drawn in a window (runWindow) or off-screen through OSMesa or EGL (the offscreen
/// flag, OffscreenContext.h: renderFrame / click / screenshot).
///
/// Keys: p pause/resume, n single step (while paused), r reset, m mesh/particles, g terrain colours (elevation / Manning's n), c screenshot,
/// v start/stop recording (./gisfluid-record-NNN/), [ / ] run slower / faster (a target of simulated s per wall s), , / . halve / double the next clicked source's discharge (PickHandler::scaleDischarge), h help, + / - vertical exaggeration, f look at the water, d back to the start view, Esc quit.
#include <osg/MatrixTransform>
#include <osgViewer/Viewer>
#include <array>
#include <atomic>
#include <functional>
#include <mutex>
#include <chrono>
#include <limits>
#include <memory>
#include <string>

#include "gisfluid/core/Simulation.h"
#include "gisfluid/core/SimulationRunner.h"
#include "gisfluid/io/ImageryRaster.h"
#include "gisfluid/viewer/FluidNode.h"

namespace gisfluid::viewer {

class TerrainNode;
class SourceMarkers;
class SimulationCallback;
class PickHandler;
class Hud;
class OffscreenContext;
class CaptureCallback;
class FrameRecorder;
class GpuFluidNode;
struct GpuWaterBuffers;
class GlForwarding;
class ForwardingCallback;

/// Where the camera starts (and returns with the manipulator's home key, space):
/// Dem the whole DEM from the south, every corner of it in the frame; Sources centred on the
/// fluid sources, about a third of the DEM across; Auto: the whole DEM (its sources lie on it),
/// and a headless screenshot with water in it looks at the water (ViewerApp::focusOnWater).
/// A scene with no terrain starts with its tank (the scene's box) in the frame, whichever the view.
/// The wheel zooms: up (X button 4) in, towards the point under the cursor, down out.
enum class HomeView { Auto, Dem, Sources };

struct ViewerSettings {
    int width = 1280, height = 720;
    bool offscreen = false;
    /// Off-screen: the drawing context's backend (OffscreenContext.h): OSMesa, or EGL on a device
    /// (offscreenHardwareOnly: the first with a hardware renderer, else the first of any).
    bool offscreenEgl = false;
    bool offscreenHardwareOnly = false;
    SurfaceMode surface = SurfaceMode::Mesh;
    double isoFraction = 0.5;       ///< render.iso
    double cellSize = -1.0;         ///< render.cell_size
    SurfaceKernel surfaceKernel = SurfaceKernel::Anisotropic;  ///< render.surface_kernel
    double verticalScale = 1.0;     ///< terrain.vertical_scale (display only)
    double frameDt = 1.0 / 30.0;    ///< time.frame_dt
    double defaultDischarge = 1.0;  ///< for clicked sources (m^3/s)
    std::string title = "gisfluid";
    HomeView view = HomeView::Auto;
    bool roughnessColours = false;  ///< render.terrain_colour roughness: the terrain coloured by Manning's n
    WaterColour waterColour = WaterColour::Depth;  ///< render.water_colour: the surface's colours at the start (key u)
    std::shared_ptr<const io::ImageryOnGrid> imagery;  ///< terrain.imagery on the DEM's extent (null: none)
    bool imageryColours = false;    ///< the terrain shows the imagery
    bool footprint = false;         ///< render.footprint max_depth: where the water has been, from the start (key w)
    double depthMax = 0.0;          ///< render.depth_max: the depth ramp's top (m); <= 0: auto (DepthRamp)
    /// Key o: writes the GIS outputs now, on the simulation's thread between frames (where the
    /// frame hooks that accumulate them run); returns what the HUD says (the paths written).
    /// Empty: nothing to save (the HUD says so).
    std::function<std::string(const Simulation&)> saveOutputs;
    /// The gauges (--gauge, --gauges): flags at these places (local x, z), and their last
    /// readings for the HUD (thread-safe; null: none).
    std::vector<std::array<float, 2>> gauges;
    std::function<std::string()> gaugeReadout;
    double seaLevel = std::numeric_limits<double>::quiet_NaN();  ///< terrain.sea_level (display; NaN: none)
    const std::atomic<bool>* stop = nullptr;  ///< set (Ctrl-C): runWindow() returns after the frame
    bool quiet = false;  ///< -q: what the viewer says (recordings, rates) goes to the Hud only
    /// fluid.device gpu: the water is a GpuFluidNode drawn from the GPU solver's buffers
    /// (setGpuWater), not a FluidNode of the (idle) CPU simulation's snapshots. Off-screen the
    /// app fills the buffers itself; in a window a WindowSolver does it each frame.
    bool gpuWater = false;
};

/// The GL handles of a realized window (OSG's GraphicsWindowX11): an X11 Display* and the
/// window's GLXContext (opaque here: no Xlib header in the viewer's API). Null: not a GLX window.
struct WindowGlContext {
    void* display = nullptr;
    void* glxContext = nullptr;
};
/// The handles of gc (null ones when gc is not an X11 GLX window).
WindowGlContext windowGlContext(osg::GraphicsContext* gc);

class ViewerApp;

/// A solver that the window advances itself, on the render thread in the update traversal, in
/// place of the SimulationRunner's thread: fluid.device gpu (the app's GpuWindowSolver), whose
/// passes run in a GL context sharing objects with the window's. The runner still runs the
/// commands (the clicked sources, reset, key o) on the render thread, on the CPU Simulation
/// beside the solver, each frame before the solver's update.
class WindowSolver {
public:
    virtual ~WindowSolver() = default;
    /// The window is realized; its GL context is gl. Throws InputError to refuse (runWindow
    /// passes it on).
    virtual void windowOpened(const WindowGlContext& gl) = 0;
    /// One update traversal: a reset first when reset (the CPU Simulation's reset has run),
    /// then one frame of time.frame_dt when advance; then the water to draw (ViewerApp::setGpuWater).
    virtual void update(ViewerApp& app, bool reset, bool advance) = 0;
    virtual long framesAdvanced() const = 0;
    /// The window's --frames / --seconds reached: no more frames advance.
    virtual bool finished() const = 0;
    /// Key f: at most a few thousand of the water's positions as they are now (a sample, not
    /// the particles), for ViewerApp::focusOn; false when there is no water.
    virtual bool waterSample(std::vector<float>& x, std::vector<float>& y, std::vector<float>& z) = 0;
};

/// True when $DISPLAY is set and an X server answers there.
bool displayAvailable();

class ViewerApp {
public:
    /// Builds the graph; offscreen also creates the off-screen context, OSMesa or EGL
    /// (std::runtime_error if not).
    ViewerApp(Simulation& sim, const ViewerSettings& settings);
    ~ViewerApp();

    osgViewer::Viewer& viewer() { return *m_viewer; }
    SimulationCallback& simulation() { return *m_simCallback; }
    PickHandler& picker() { return *m_picker; }
    FluidNode* fluid() { return m_fluid.get(); }
    const ViewerSettings& settings() const { return m_settings; }

    // ---- off-screen ----
    /// The off-screen context the frames are drawn in (null in a window): a GPU solver's context
    /// shares its objects with it (OffscreenContext::handle, eglDisplay/eglContext).
    OffscreenContext* offscreen() { return m_offscreen.get(); }
    /// ViewerSettings::gpuWater: the buffers and the box of the water the next frame draws, and
    /// the GPU run's time, frames and counters for the Hud (instead of the idle CPU simulation's).
    void setGpuWater(const GpuWaterBuffers& buffers, const osg::BoundingBox& box, double time, long frame,
                     const SimulationCounters& counters, const std::vector<Emitter>& sources, const StageTimes& stageMs = {});
    /// The Hud's device after the method, e.g. "gpu: llvmpipe (LLVM 15.0.6, 256 bits), glx".
    void setDeviceLabel(const std::string& label);
    /// Hud::setStageTimesUntimed: why the stage times are not measured ("": they are; a literal).
    void setStageTimesUntimed(const char* why);
    Hud& hud() { return *m_hud; }
    /// The depth ramp's top in use (m): the water's, the footprint's and their legends'.
    float depthRampTop() const;
    GpuFluidNode* gpuFluid() { return m_gpuFluid.get(); }
    /// One viewer.frame() (event, update, draw) then glFinish(). The render time goes to
    /// stageMs().render (the simulation's own time inside the update is not counted there).
    void renderFrame();
    /// A left click (press + release) at window pixel (px, py), origin top left like X11,
    /// pushed into the viewer's event queue and handled by an event traversal (PickHandler).
    void click(int px, int py);
    /// Writes the last rendered frame as PNG (atomically). Throws InputError naming the path.
    void writeScreenshot(const std::string& path);

    // ---- window ----
    /// fluid.device gpu: the window advances `solver` in its update traversal (WindowSolver)
    /// instead of starting the SimulationRunner's thread. Set before runWindow(); not owned.
    void setWindowSolver(WindowSolver* solver);
    /// A click (as click()) to be pushed into the event queue after the window's first frame.
    void queueClick(int px, int py) { m_pendingClick = true; m_clickX = px; m_clickY = py; }
    /// The window plays the scene's frames (time.frame_dt each) at this many a wall second,
    /// whatever the display's rate, and its recordings hold at most this many drawn frames a
    /// wall second, the rate their videos play at: a video plays as the window was seen.
    static constexpr double kWindowFramesPerSecond = 30.0;
    /// Opens the window and runs until it is closed (Esc) or, when maxFrames >= 0, for that many
    /// simulated frames, or until the simulation reaches maxSimSeconds (> 0). The simulation runs
    /// on the SimulationRunner's thread meanwhile, at a target rate of kWindowFramesPerSecond x
    /// time.frame_dt simulated seconds a wall second (keys [ and ] change it); the Simulation is
    /// the caller's again when this returns. screenshotPath (non-empty): the last frame is
    /// written there. @return frames drawn
    long runWindow(long maxFrames, double maxSimSeconds, const std::string& screenshotPath);
    /// The window's frames drawn and its wall seconds in the last runWindow().
    long windowFramesDrawn() const { return m_windowFrames; }
    double windowSeconds() const { return m_windowSeconds; }
    SimulationRunner& runner() { return *m_runner; }
    /// When the window's first frame was on screen (the epoch: none yet).
    std::chrono::steady_clock::time_point firstFrameAt() const { return m_firstFrameAt; }

    /// Display exaggeration (the scene transform and the hillshade).
    void setVerticalScale(double s);
    double verticalScale() const { return m_verticalScale; }

    /// Points the camera at the water (the bulk of the particles, a little around it) and makes
    /// that the home view. @return false when there is no water
    bool focusOnWater();
    /// The same for water at these positions (world metres; e.g. a GPU run's position sample).
    bool focusOn(const std::vector<float>& x, const std::vector<float>& y, const std::vector<float>& z);
    /// Back to the start view (HomeView).
    void homeCamera();
    /// The home view from the south, 50 degrees up, every corner of the world box lo..hi in the frame.
    void fitBoxInView(const osg::Vec3d& lo, const osg::Vec3d& hi);

    /// The key handler's actions.
    void toggleSurface();
    void toggleHelp();
    /// The terrain's colours, in turn: elevation, the bed's roughness (Manning's n), the imagery
    /// (when one is loaded).
    void toggleRoughnessColours();
    /// Key w: the footprint (where the water has been) on the terrain, or not; the first time
    /// it starts measuring the depth every frame (SimulationRunner::setFootprintWanted).
    void toggleFootprint();
    void requestScreenshot(const std::string& path);

    // ---- recording (FrameRecorder.h) ----
    /// Starts recording: numbered PNGs in @p dir and/or a video @p video ("" none), every
    /// @p every-th frame drawn (the window) or given to recordFrame() (off-screen). The
    /// recording's path goes to the Hud and stderr. Throws InputError.
    void startRecording(const std::string& dir, const std::string& video, long every, double fps);
    /// Ends the recording (the video is finished and renamed); says where it went. Throws
    /// InputError when the video failed.
    void stopRecording();
    bool recording() const { return bool(m_recorder); }
    /// Off-screen: the frame just rendered goes to the recording.
    void recordFrame();
    /// Key v: recording into the first free ./gisfluid-record-NNN/, or stops it.
    void toggleRecording();
    /// Key o: ViewerSettings::saveOutputs on the simulation's thread; the HUD says the result.
    void saveOutputs();
    /// Keys ] and [: the simulation's target rate (simulated s per wall s, SimulationRunner::
    /// setTargetRate) times @p factor; without a target it starts at the rate measured now.
    void changeRate(double factor);

private:
    void buildGraph();
    void setUpCamera();
    /// The snapshot's footprint on the terrain, while the terrain shows it, in the ramp as it
    /// is (updateDepthRamp grows it the same frame where the footprint is deeper).
    void showFootprintOf(const SimulationSnapshot& s);
    /// The water's depths seen this frame into the ramp; where it grew, every user of it anew.
    void updateDepthRamp();
    void applyDepthRamp();
    DepthRamp m_depthRamp;            ///< the particle radius', render.depth_max
    float m_footprintDeepest = 0.f;   ///< of the footprint last shown (m)
    long m_rampFrame = 0;             ///< the frame of the snapshot the ramp last saw (a reset goes back)
    /// After realize, the window's context current: OSG's GL calls made to reach it where they
    /// do not (another vendor's GLX) or GISFLUID_GL_FORWARD=1 (GlDispatch.h); says when they
    /// cannot (stderr and the Hud).
    void forwardWindowGl();
    std::unique_ptr<GlForwarding> m_windowForward;
    osg::ref_ptr<ForwardingCallback> m_forwardCallback;
    long m_forwardCounts[3] = {0, 0, 0};  ///< the window's draws; the table set again at their start; still set at their end
    void refreshHud();
    void pushClick(int px, int py);
    double timedFrame();
    std::vector<Emitter> currentSources() const;
    /// The update traversal's WindowSolver frame (after the runner's commands).
    void updateWindowSolver();
    WindowSolver* m_windowSolver = nullptr;
    bool m_stepWanted = false, m_resetWanted = false;  ///< keys n and r for the WindowSolver

    Simulation& m_sim;
    ViewerSettings m_settings;
    double m_verticalScale;
    std::unique_ptr<OffscreenContext> m_offscreen;
    std::unique_ptr<SimulationRunner> m_runner;
    osg::ref_ptr<osgViewer::Viewer> m_viewer;
    osg::ref_ptr<osg::Group> m_root;
    osg::ref_ptr<osg::MatrixTransform> m_world;
    osg::ref_ptr<TerrainNode> m_terrain;
    osg::ref_ptr<FluidNode> m_fluid;
    osg::ref_ptr<GpuFluidNode> m_gpuFluid;
    std::shared_ptr<const SimulationSnapshot> m_gpuShown;  ///< the GPU run's state for the Hud (no particles)
    osg::ref_ptr<SourceMarkers> m_markers;
    osg::ref_ptr<SimulationCallback> m_simCallback;
    osg::ref_ptr<PickHandler> m_picker;
    osg::ref_ptr<Hud> m_hud;
    osg::ref_ptr<CaptureCallback> m_capture;
    double m_fps = -1.0;
    double m_lastRenderMs = 0.0;
    long m_framesDrawn = 0;
    double m_lastFrameTime = -1.0;
    int m_screenshotCount = 0;
    std::mutex m_saveMutex;
    std::string m_saveMessage;  ///< from the simulation's thread to the HUD (m_saveMutex)
    std::unique_ptr<FrameRecorder> m_recorder;
    bool m_recordingKeyFolder = false;  ///< the recording's folder is key v's own (./gisfluid-record-NNN)
    void say(const std::string& text);
    double m_renderMsPending = 0.0;
    long m_windowFrames = 0;
    std::chrono::steady_clock::time_point m_firstFrameAt{};
    double m_windowSeconds = 0.0;
    bool m_pendingClick = false;
    int m_clickX = 0, m_clickY = 0;

    friend class KeyHandler;
    friend class HudUpdater;
};

}  // namespace gisfluid::viewer
