#pragma once
/// @file Hud.h
/// The head-up display: an orthographic post-render camera with text. Top left: FPS, particles,
/// simulated time, milliseconds per stage of the last frame (neighbours, density, forces,
/// terrain, surface, render), sources, the cursor's map coordinates and elevation. Bottom: a
/// one-line key hint, and the help overlay (toggled with h). Right: the map's aids, drawn with
/// OSG geometry in the same ortho camera and recomputed from the camera each frame
/// (updateMapAids): a north arrow below the stats (the DEM's north, OSG +y, projected to the screen),
/// the legend of the terrain's colour ramp below it (the elevation ramp of shaders/terrain.frag
/// from the DEM's lowest to its highest height, or the Manning's n ramp while the terrain is
/// coloured by roughness), and a scale bar in metres at the bottom (chooseScaleBar). Each keeps
/// 24 px off the window's right edge, where the tests read the background.
#include <osg/Camera>
#include <osg/Geometry>
#include <osgText/Text>
#include <functional>
#include <string>

#include "gisfluid/core/Simulation.h"
#include "gisfluid/core/SimulationRunner.h"

namespace gisfluid::viewer {

class PickHandler;

/// A scale bar: a round length (1, 2 or 5 x 10^k metres) and its length on screen.
struct ScaleBar {
    double metres = 0.0;
    double pixels = 0.0;
    std::string label;  ///< "500 m", "2 km", "0.5 m"
};
/// The fraction of the view's width a scale bar aims at; the round length nearest to it (in
/// ratio) is chosen, so the bar spans 0.2 / sqrt(2.5) .. 0.2 * sqrt(2.5) = 12.6 .. 31.6 % of it
/// (the widest gap of the 1-2-5 ladder is 2 -> 5).
constexpr double kScaleBarFraction = 0.2;
/// The scale bar for a view of viewWidthPx pixels at metresPerPixel (> 0, at the view's centre).
ScaleBar chooseScaleBar(double metresPerPixel, double viewWidthPx);

/// What the map aids need of the camera: the view and projection matrices (OSG frame: x east,
/// y north, z up), the point the camera orbits and its distance to it.
struct MapView {
    osg::Matrixd view, projection;
    osg::Vec3d centre;
    double distance = 0.0;
};

class Hud : public osg::Camera {
public:
    Hud(const Simulation& sim, const PickHandler* picker, int width, int height);

    void resize(int width, int height);
    void toggleHelp();
    bool helpShown() const { return m_helpShown; }
    /// Recomputes the scale bar and the north arrow from the camera, and shows the legend of the
    /// ramp in use (roughnessShown: Manning's n, else elevation).
    /// imageryShown: the terrain shows the draped image (no ramp: the terrain legend is hidden).
    void updateMapAids(const MapView& view, bool roughnessShown, bool imageryShown = false);
    /// The water legend: depth (m) or, speed true, speed (m/s).
    void setWaterLegend(bool speed);
    /// The depth ramp's top (m; DepthRamp): the water's depth legend and the footprint's.
    void setDepthRampMax(double top);
    /// The water legend is drawn only while a water surface is (its blue is the water's own).
    void setWaterLegendShown(bool shown);
    /// The terrain shows the footprint (key w): its depths get a legend of their own ("max
    /// depth m", left of the water's) where the water's legend does not tell depth (the water
    /// coloured by speed, or no surface drawn).
    void setFootprintLegend(bool footprintShown);
    bool footprintLegendShown() const;
    /// The labels last set: the water legend's top (">= 10"), the footprint legend's.
    std::string waterLegendTop() const { return m_water.top->getText().createUTF8EncodedString(); }
    std::string footprintLegendTop() const { return m_footprint.top->getText().createUTF8EncodedString(); }
    /// The scale bar last drawn (metres 0: none, e.g. no terrain).
    const ScaleBar& scaleBar() const { return m_bar; }
    /// The north arrow's direction on screen last drawn (radians from +x, counter-clockwise; pi/2 is up).
    double northAngle() const { return m_northAngle; }
    /// A line under the stats (key c, v: where the file went); empty: none.
    void setMessage(const std::string& text) { m_message = text; }
    /// A line under the stats asked for at every refresh (the gauges' last readings); it may be
    /// called from the render thread while the solver writes what it reads (it locks its own).
    void setReadout(std::function<std::string()> readout) { m_readout = std::move(readout); }
    /// The simulation's target rate (keys [ ]; <= 0: none, the display's pace), shown beside its rate.
    void setTargetRate(double r) { m_targetRate = r; }
    /// The particle count shown instead of the snapshot's (a GPU run: its particles stay on the
    /// GPU, the snapshot it shows carries none).
    void showParticleCount(std::size_t n) { m_particleCount = n; m_particleCountSet = true; }
    /// Where the steps run, shown after the method (e.g. "gpu: llvmpipe (LLVM 15.0.6, 256
    /// bits), glx"); empty (the default): nothing, the cpu device.
    void setDevice(const std::string& device) { m_device = device; }
    /// Why the stage times are not measured (the gpu device where its passes are not timed);
    /// non-empty: the ms/frame line says so instead of showing zeros. Empty: the times. A string
    /// with static storage (a literal): it is kept, not copied (set at every GPU frame).
    void setStageTimesUntimed(const char* why) { m_untimed = why ? why : ""; }
    /// The stats text as last refreshed (what the top left shows).
    std::string statsText() const { return m_stats->getText().createUTF8EncodedString(); }
    /// Refreshes the text; fps < 0 when unknown. Stage times are shown per simulated frame since
    /// the last refresh; renderMs is the last frame's draw time.
    /// roughnessShown: the terrain is coloured by Manning's n (the status line gives the scale).
    /// The particles, time, sources and stage times are the snapshot's (null: none yet).
    void refresh(const SimulationSnapshot* snapshot, double fps, double renderMs, const char* surfaceShown,
                 bool paused, double verticalScale, bool roughnessShown = false);

private:
    std::size_t m_particleCount = 0;
    bool m_particleCountSet = false;
    const Simulation& m_sim;
    const PickHandler* m_picker;
    osg::ref_ptr<osgText::Text> m_stats, m_hint, m_help;
    osg::ref_ptr<osg::Geode> m_helpGeode;
    osg::ref_ptr<osg::Geometry> m_helpPanel;  ///< behind the help text
    bool m_helpShown = false;
    void buildMapAids();
    void placeMapAids();
    osg::ref_ptr<osg::Geometry> m_barGeom, m_arrowGeom, m_elevLegend, m_roughLegend;
    /// a legend of the water's ramp (shaders/water.frag): its bar and labels
    struct RampLegend {
        osg::ref_ptr<osg::Geometry> bar;
        osg::ref_ptr<osgText::Text> title, top, mid, bottom;
        void label(double topValue, bool atLeast);
        void show(bool shown);
    };
    RampLegend m_water;      ///< left of the terrain's
    RampLegend m_footprint;  ///< left of the water's, or in its place
    bool m_waterSpeed = false, m_waterShown = false, m_footprintShown = false;
    double m_depthTop = 1.0;
    float m_footprintDx = 0.f;
    osg::ref_ptr<osgText::Text> m_barLabel, m_arrowLabel, m_legendTitle, m_legendTop, m_legendMid, m_legendBottom;
    ScaleBar m_bar;
    double m_northAngle = 1.5707963267948966;
    bool m_legendRoughness = false, m_legendImagery = false;
    std::string m_message;
    std::function<std::string()> m_readout;
    std::string m_device;
    const char* m_untimed = "";
    double m_targetRate = 0.0;
    int m_width = 0;
    StageTimes m_lastMs;      ///< the stage totals at the last refresh that saw a new frame
    long m_lastFrames = 0;    ///< its frame count
    StageTimes m_perFrameMs;  ///< what the Hud shows: ms per frame over the frames since the one before
    int m_height;
};

/// The help text (keys and mouse).
const char* helpText();

}  // namespace gisfluid::viewer
