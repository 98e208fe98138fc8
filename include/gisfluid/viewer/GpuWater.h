#pragma once
/// @file GpuWater.h
/// The GPU solver's water drawn straight from its buffers (fluid.device gpu, off-screen): no
/// particle comes back to the CPU for a frame. The buffers are GL names of the solver's
/// context (gpu::ComputeContext), which shares its objects with the viewer's off-screen
/// context, OSMesa or EGL (OffscreenContext::handle, eglContext), so OSG's context binds them
/// as vertex arrays:
///   GpuParticleDrawable  the x, y, z position buffers (three float arrays, structure of arrays
///                        as the solver keeps them) as three float attributes, drawn as point
///                        sprites with FluidNode's particle look (particles.frag);
///   GpuSurfaceDrawable   the GPU Marching Cubes' triangles (gpu::GpuSurface: position,
///                        normal, depth and speed, 8 floats a vertex, 3 vertices a triangle)
///                        with the water shading and the depth or speed colours of the CPU
///                        surface (water.frag; render.water_colour, FluidNode's key u).
/// Neither keeps the buffers alive; whoever fills them (the app) calls setBuffers() with the
/// names and counts of the frame to draw, after the solver's context has finished its passes.
#include <osg/Drawable>
#include <osg/Geode>
#include <osg/Uniform>
#include <cstdint>

#include "gisfluid/viewer/FluidNode.h"

namespace gisfluid::viewer {

/// What the GPU solver holds for a frame (GL buffer names; 0: none).
struct GpuWaterBuffers {
    unsigned x = 0, y = 0, z = 0;   ///< positions, `count` floats each
    std::uint32_t count = 0;        ///< particles
    unsigned surface = 0;           ///< triangles: 8 floats a vertex (position, normal, depth, speed)
    std::uint32_t surfaceVertices = 0;
    float surfaceDeepest = 0.f;     ///< the deepest vertex depth (m; GpuSurface::deepestDepth)
};

/// A drawable whose draw binds buffers it does not own; its bound is set by the caller (the
/// positions are not on the CPU).
class GpuBufferDrawable : public osg::Drawable {
public:
    GpuBufferDrawable();
    void setBox(const osg::BoundingBox& box) { m_box = box; dirtyBound(); }
    osg::BoundingBox computeBoundingBox() const override { return m_box; }

protected:
    osg::BoundingBox m_box;
};

class GpuParticleDrawable : public GpuBufferDrawable {
public:
    GpuParticleDrawable() = default;
    GpuParticleDrawable(const GpuParticleDrawable& o, const osg::CopyOp& op) : GpuBufferDrawable(o) { (void)op; }
    META_Object(gisfluid, GpuParticleDrawable)
    void set(unsigned x, unsigned y, unsigned z, std::uint32_t count) { m_x = x; m_y = y; m_z = z; m_count = count; }
    void drawImplementation(osg::RenderInfo& ri) const override;
    /// The vertex attribute locations of x, y and z (gpu_particles.vert): x at 0, since a
    /// compatibility context draws only when attribute 0 (gl_Vertex's) is enabled.
    static constexpr unsigned kAttribX = 0, kAttribY = 10, kAttribZ = 11;

private:
    unsigned m_x = 0, m_y = 0, m_z = 0;
    std::uint32_t m_count = 0;
};

class GpuSurfaceDrawable : public GpuBufferDrawable {
public:
    GpuSurfaceDrawable() = default;
    GpuSurfaceDrawable(const GpuSurfaceDrawable& o, const osg::CopyOp& op) : GpuBufferDrawable(o) { (void)op; }
    META_Object(gisfluid, GpuSurfaceDrawable)
    void set(unsigned vertices, std::uint32_t count) { m_vbo = vertices; m_count = count; }
    /// Which of the vertex's values a_value reads: its depth (float 6) or its speed (float 7).
    void setValue(WaterColour colour) { m_valueFloat = colour == WaterColour::Speed ? 7 : 6; }
    void drawImplementation(osg::RenderInfo& ri) const override;
    static constexpr unsigned kAttribPosition = 0, kAttribNormal = 10, kAttribValue = 12;  ///< gpu_water.vert
    static constexpr int kStride = 8 * sizeof(float);

private:
    unsigned m_vbo = 0;
    std::uint32_t m_count = 0;
    unsigned m_valueFloat = 6;
};

/// The water node of a GPU run: the particles or the surface, as `render.surface` says (the
/// surface mode draws the surface only; particles the sprites only), the surface coloured by
/// depth or speed (FluidNode's ramps: depthRampMax, speedRampMax).
class GpuFluidNode : public osg::Geode {
public:
    GpuFluidNode(float particleRadius, SurfaceMode mode, WaterColour colour = WaterColour::Depth);
    /// Depth <-> speed colours of the surface (both are in its vertices). @return the new one
    WaterColour toggleWaterColour();
    WaterColour waterColour() const { return m_colour; }
    /// The depth ramp's top (m; the viewer's DepthRamp, as FluidNode's).
    void setDepthRampMax(float top);
    /// The deepest vertex of the surface last set (m; the one word the GPU reduced it to); 0
    /// without a surface, as FluidNode::deepestShown.
    float deepestShown() const { return m_deepest; }
    /// The frame to draw, and a box that holds all of it (world frame).
    void setBuffers(const GpuWaterBuffers& b, const osg::BoundingBox& box);
    void setViewportHeight(float px) { m_viewportHeight->set(px); }
    SurfaceMode shown() const { return m_mode; }
    std::uint32_t triangles() const { return m_triangles; }

private:
    SurfaceMode m_mode;
    osg::ref_ptr<GpuParticleDrawable> m_points;
    osg::ref_ptr<GpuSurfaceDrawable> m_surface;
    osg::ref_ptr<osg::Uniform> m_viewportHeight;
    osg::ref_ptr<osg::Uniform> m_valueMax;  ///< u_valueMax: the ramp's top
    float m_radius;
    WaterColour m_colour;
    float m_depthTop;
    float m_deepest = 0.f;
    std::uint32_t m_triangles = 0;
};

}  // namespace gisfluid::viewer
