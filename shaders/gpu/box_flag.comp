// The particles the sources' emission reads (Simulation::emitBeside): those over a source's
// footprint, each box (xmin, xmax, zmin, zmax) a nozzle's columns and one spacing around them
// (what discColumnStarts and emitLayerStack look at). Keep[i] = 1 inside any box, counted in
// FlagCount[0].
layout(local_size_x = 128) in;
SSBO_POSITIONS
#include "compact.glsl"
layout(std430, binding = 31) buffer InletBoxes { vec4 Box[]; };
uniform uint n, boxCount;

void main() {
    uint i = globalIndex();
    if (i >= n) return;
    float x = X[i], z = Z[i];
    bool in_ = false;
    for (uint b = 0u; b < boxCount; ++b) {
        vec4 q = Box[b];
        in_ = in_ || (x >= q.x && x <= q.y && z >= q.z && z <= q.w);
    }
    Keep[i] = in_ ? 1u : 0u;
    if (in_) atomicAdd(FlagCount[0], 1u);
}
