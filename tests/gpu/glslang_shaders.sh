#!/usr/bin/env bash
# gpu.shaders_glslang: every shader gisfluid compiles, checked by Khronos' reference front end
# (glslangValidator, Debian glslang-tools) as well as by whichever driver runs it. The lists come
# from the sources: the compute passes are those embedded in the gpu library (the assembled
# text, exactly as ComputeProgram hands it to the driver, from gisfluid-shader-source), checked
# against shaders/gpu/*.comp; the drawing shaders are every shaders/*.vert and *.frag (read from
# disk as they are by the viewer), and each vertex + fragment pair a loadProgram() call in
# src/viewer names is linked (the interface between the stages must match).
#   Compute: -G (SPIR-V under OpenGL semantics, stricter than plain validation: every buffer
#   block needs its binding) with --aml (it gives the plain uniforms, which the program finds by
#   glGetUniformLocation, the locations SPIR-V would need) and --spirv-val (the SPIR-V
#   validator on the result). Drawing: plain OpenGL validation; -G needs GLSL 3.30 or later and
#   they are GLSL 1.20 for OSG's compatibility context.
# Any error, or any warning, fails the test.
# usage: glslang_shaders.sh SHADER_SOURCE_TOOL SOURCE_DIR WORK_DIR
set -uo pipefail
tool=$1 src=$2 work=$3
if ! command -v glslangValidator >/dev/null; then
  echo "glslangValidator not found: install Debian's glslang-tools (bash scripts/deps.sh)" >&2
  exit 1
fi
glslangValidator --version | head -1
rm -rf "$work" && mkdir -p "$work/comp" || exit 1
failed=0
# check LABEL ARGS...: glslangValidator ARGS; fails on a non-zero status or a WARNING line.
check() {
  local label=$1 out rc
  shift
  out=$(glslangValidator "$@" 2>&1)
  rc=$?
  if ((rc != 0)) || grep -q "WARNING" <<<"$out"; then
    echo "FAIL $label (glslangValidator $*: status $rc):"
    echo "$out"
    failed=$((failed + 1))
  else
    echo "ok   $label"
  fi
}

# The compute passes: the library's embedded list must be the source tree's (a stale build or a
# pass left out of the embedding would otherwise go unchecked).
"$tool" --all "$work/comp" || { echo "FAIL: $tool --all $work/comp"; exit 1; }
embedded=$("$tool" --list | sort)
on_disk=$(cd "$src/shaders/gpu" && ls -1 *.comp | sort)
if [ "$embedded" != "$on_disk" ]; then
  echo "FAIL: the embedded passes are not shaders/gpu/*.comp:"
  diff <(echo "$embedded") <(echo "$on_disk")
  failed=$((failed + 1))
fi
passes=0
for name in $embedded; do
  # Line L of a message is line L of the pass, 10000 + L of common.glsl, 20000 + L of an include.
  check "compute $name" -G --aml --spirv-val -S comp -o /dev/null "$work/comp/$name"
  passes=$((passes + 1))
done
((passes > 0)) || { echo "FAIL: no compute pass listed"; failed=$((failed + 1)); }

# The drawing shaders, each on its own.
drawing=0
for f in "$src"/shaders/*.vert "$src"/shaders/*.frag; do
  [ -e "$f" ] || continue
  check "drawing $(basename "$f")" "$f"
  drawing=$((drawing + 1))
done
((drawing > 0)) || { echo "FAIL: no drawing shader found in $src/shaders"; failed=$((failed + 1)); }

# Each program the viewer links: loadProgram("name") is name.vert + name.frag,
# loadProgram("v", "f") is v.vert + f.frag.
pairs=0
while read -r call; do
  names=($(grep -oE '"[a-z_0-9]+"' <<<"$call" | tr -d '"'))
  vert=${names[0]} frag=${names[1]:-${names[0]}}
  check "program $vert.vert + $frag.frag" -l "$src/shaders/$vert.vert" "$src/shaders/$frag.frag"
  pairs=$((pairs + 1))
done < <(grep -ohE 'loadProgram\("[a-z_0-9]+"(, *"[a-z_0-9]+")?\)' "$src"/src/viewer/*.cpp | sort -u)
((pairs > 0)) || { echo "FAIL: no loadProgram(\"...\") call found in $src/src/viewer"; failed=$((failed + 1)); }

echo "$passes compute passes, $drawing drawing shaders, $pairs programs; $failed failed"
((failed == 0))
