// Exclusive prefix sum, pass 2: adds the scanned total of the blocks before each value's block.
layout(local_size_x = 256) in;
SSBO_SCAN
uniform uint count;

void main() {
    uint i = globalIndex();
    if (i < count) ScanData[i] += ScanSums[i / 256u];
}
