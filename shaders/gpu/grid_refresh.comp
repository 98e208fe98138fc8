// The slots' positions brought up to date without sorting again (GpuNeighbors::refreshPositions):
// while wcsph's neighbour list holds, the slots keep the particles they had when it was built,
// and only where those particles are now is copied into SPos.
layout(local_size_x = 128) in;
SSBO_POSITIONS SSBO_SORTED SSBO_SORTED_POS
uniform uint n;

void main() {
    uint k = globalIndex();
    if (k >= n) return;
    uint i = Sorted[k];
    SPos[k] = vec4(X[i], Y[i], Z[i], 0.0);
}
