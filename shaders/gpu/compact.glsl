// The buffers of the stream compaction (GpuSimulation: removal, the inlets' query): per particle
// a keep flag and, after the exclusive scan of the flags (GpuScan), its place among the kept;
// the counts a flag pass adds up. Bindings from 26 on, after common.glsl's.
layout(std430, binding = 26) buffer KeepFlags { uint Keep[]; };
layout(std430, binding = 27) buffer KeepOffsets { uint Offset[]; };
layout(std430, binding = 30) buffer FlagCounts { uint FlagCount[4]; };
