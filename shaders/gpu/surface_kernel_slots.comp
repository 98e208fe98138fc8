// GPU surface, anisotropic kernels in slot order: after the centre grid's counting sort, each
// slot's kernel (surface_aniso.comp's, in particle order) is copied next to its neighbours'
// (two vec4 a slot) and its squared reach into SPos.w, so that the field pass reads consecutive
// memory and rejects by distance the ~96 % of candidates no kernel reaches (an interior kernel
// reaches h, the 27 cells of edge maxStretch h span 4.8 h).
layout(local_size_x = 128) in;
SSBO_SORTED SSBO_SORTED_POS
#include "surface.glsl"
SSBO_SURFACE_KERNELS SSBO_SURFACE_SLOT_KERNELS
uniform uint n;
uniform float h;

void main() {
    uint s = globalIndex();
    if (s >= n) return;
    uint o = kKernelFloats * Sorted[s];
    float reach = Kernel[o + 7u] * h;
    SPos[s].w = reach * reach;
    SlotKernel[2u * s] = vec4(Kernel[o], Kernel[o + 1u], Kernel[o + 2u], Kernel[o + 3u]);
    SlotKernel[2u * s + 1u] = vec4(Kernel[o + 4u], Kernel[o + 5u], Kernel[o + 6u], 0.0);
}
