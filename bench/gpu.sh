#!/usr/bin/env bash
# The GPU figures, on a machine with a GPU (docs/performance.md, "GPU path"):
#   bash bench/gpu.sh [OUT.json] [SIZES]
# builds gisfluid-bench (Release, no tests) into build-gpu/, checks which OpenGL renderer the
# compute context gets (EGL on the GPU's driver; OSMesa's llvmpipe where there is none), and
# runs `gisfluid-bench --gpu-summary` (default sizes 128k, 1M, 4M, 16M: wcsph's accelerations on
# the GPU, the CPU solver beside it up to 1M; then a whole GPU frame of 1/30 s of a column of
# that many particles settling in its tank, and the GPU Marching Cubes surface of it on its
# sparse lattice: the frame with the surface; then, for the sizes up to 1M, the bundled Jacksboro
# flood of about that many particles of r = 1 m on the GPU with its surface: its real-time
# factor). Fits a few minutes on an H100/H200 with 16 cores.
# Writes OUT.json (default bench/results/gpu-<date>.json) and prints its tables (bench/gpu_table.py).
# This builds on the GPU machine itself, with the project's Debian packages there; for a lent
# machine that has none of them, bench/device_bundle.sh + bench/device_run.sh.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD="${GISFLUID_GPU_BUILD:-$ROOT/build-gpu}"
OUT="${1:-$ROOT/bench/results/gpu-$(date -u +%Y%m%d-%H%M).json}"
SIZES="${2:-128000,1000000,4000000,16000000}"
T0=$(date +%s)
cmake -S "$ROOT" -B "$BUILD" -DCMAKE_BUILD_TYPE=Release -DGISFLUID_BUILD_TESTS=OFF \
      -DGISFLUID_BUILD_VALIDATION=OFF >/dev/null
cmake --build "$BUILD" --target gisfluid-bench -j"$(nproc)" >/dev/null
echo "gpu.sh: built in $(( $(date +%s) - T0 )) s" >&2
command -v nvidia-smi >/dev/null && nvidia-smi --query-gpu=name,driver_version,memory.total --format=csv,noheader >&2 || true
mkdir -p "$(dirname "$OUT")"
"$BUILD/bin/gisfluid-bench" --gpu-summary "$OUT" --gpu-sizes "$SIZES" || echo "gpu.sh: the summary ended with errors (listed below)" >&2
python3 "$ROOT/bench/gpu_table.py" "$OUT"
echo "gpu.sh: wrote $OUT ($(( $(date +%s) - T0 )) s in all)" >&2
