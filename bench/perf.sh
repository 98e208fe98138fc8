#!/usr/bin/env bash
# Regenerates the measured tables of docs/performance.md on this machine:
#   bash bench/perf.sh [BEFORE.json]
# builds gisfluid-bench (Release) into build-bench/, runs `gisfluid-bench --summary`, and replaces
# the text between the "tables" markers of docs/performance.md with bench/perf_report.py's
# tables (BEFORE.json, optional, is a summary of an older build shown next to them).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD="${GISFLUID_BENCH_BUILD:-$ROOT/build-bench}"
cmake -S "$ROOT" -B "$BUILD" -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$BUILD" --target gisfluid-bench -j"$(nproc)" >/dev/null
OUT="$BUILD/perf-summary.json"
"$BUILD/bin/gisfluid-bench" --summary "$OUT"
TABLES="$(python3 "$ROOT/bench/perf_report.py" "$OUT" "$@")"
python3 - "$ROOT/docs/performance.md" "$TABLES" <<'EOF'
import sys
path, tables = sys.argv[1], sys.argv[2]
doc = open(path).read()
a, b = "<!-- tables:begin -->", "<!-- tables:end -->"
i, j = doc.index(a) + len(a), doc.index(b)
open(path, "w").write(doc[:i] + "\n" + tables + "\n" + doc[j:])
EOF
echo "docs/performance.md: tables regenerated from $OUT"
