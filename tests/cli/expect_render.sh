#!/usr/bin/env bash
# Runs fluidray-render on good input and checks: exit 0, a non-empty PNG, and (when asked) a
# depth EXR and a stats.json holding every key SPEC "Offline command line" promises.
# Usage: expect_render.sh BIN OUTDIR [ARGS...]; "@OUT@" in ARGS is replaced by OUTDIR.
set -u
bin=$1 out=$2
shift 2
rm -rf "$out" && mkdir -p "$out"
args=()
for a in "$@"; do args+=("${a//@OUT@/$out}"); done
"$bin" "${args[@]}"
rc=$?
if [ "$rc" -ne 0 ]; then echo "FAIL: exit status $rc"; exit 1; fi
fail=0
for f in "$out"/*.png "$out"/*.exr "$out"/*.json; do
  [ -e "$f" ] || continue
  if [ ! -s "$f" ]; then echo "FAIL: $f is empty"; fail=1; fi
done
if ! ls "$out"/*.png >/dev/null 2>&1; then echo "FAIL: no PNG written"; fail=1; fi
if [ -n "$(ls -A "$out" | grep '^\.')" ]; then echo "FAIL: temporary files left"; ls -lA "$out"; fail=1; fi
if [ -e "$out/stats.json" ]; then
  for key in particles thick_particles preprocess_s total render_s rays kernels_per_ray_mean \
             samples_per_ray_mean scaling_fit name coeffs width height mode threads; do
    if ! grep -q "\"$key\":" "$out/stats.json"; then echo "FAIL: stats.json has no \"$key\""; fail=1; fi
  done
  cat "$out/stats.json" | head -40
fi
[ "$fail" -eq 0 ] && echo "ok"
exit $fail
