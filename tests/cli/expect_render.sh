#!/usr/bin/env bash
# Runs fluidray-render on good input and checks, every one on every run: exit 0, no error line
# on stderr, no temporary file left, image.png of W x H with at least MIN fluid pixels
# (image_check), depth.exr of W x H without NaN and with a hit, and a stats.json holding every
# key SPEC "Offline command line" promises, with the asked width.
# Usage: expect_render.sh BIN IMAGE_CHECK OUTDIR W H MIN_FLUID [ARGS...]; the script adds
# --width W --height H --out OUTDIR/image.png --depth-out OUTDIR/depth.exr --stats
# OUTDIR/stats.json; "@OUT@" in ARGS is replaced by OUTDIR. MIN_FLUID "covered:N" counts every
# pixel that is not background instead (for the greyscale colour map).
set -u
bin=$1 check=$2 out=$3 w=$4 h=$5 min=$6
shift 6
rm -rf "$out" && mkdir -p "$out"
args=()
for a in "$@"; do args+=("${a//@OUT@/$out}"); done
"$bin" "${args[@]}" --width "$w" --height "$h" --out "$out/image.png" --depth-out "$out/depth.exr" \
    --stats "$out/stats.json" 2>"$out.stderr"
rc=$?
cat "$out.stderr"
if [ "$rc" -ne 0 ]; then echo "FAIL: exit status $rc"; exit 1; fi
fail=0
if grep -q 'error' "$out.stderr"; then echo "FAIL: an error on stderr"; fail=1; fi
if [ -n "$(ls -A "$out" | grep '^\.')" ]; then echo "FAIL: temporary files left"; ls -lA "$out"; fail=1; fi
if [ "${min#covered:}" != "$min" ]; then
  "$check" png-covered "$out/image.png" "$w" "$h" "${min#covered:}" || fail=1
else
  "$check" png "$out/image.png" "$w" "$h" "$min" || fail=1
fi
"$check" depth "$out/depth.exr" "$w" "$h" 1 || fail=1
if [ -f "$out/stats.json" ]; then
  for key in particles thick_particles preprocess_s total render_s rays kernels_per_ray_mean \
             samples_per_ray_mean scaling_fit width height mode threads; do
    if ! grep -q "\"$key\":" "$out/stats.json"; then echo "FAIL: stats.json has no \"$key\""; fail=1; fi
  done
  grep -q "\"width\": $w," "$out/stats.json" || { echo "FAIL: stats.json width is not $w"; fail=1; }
else
  echo "FAIL: no stats.json"; fail=1
fi
[ "$fail" -eq 0 ] && echo "ok"
exit $fail
