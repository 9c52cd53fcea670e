#!/usr/bin/env bash
# Renders the fixture's depth twice (the fast path and --reference) and checks that
# `fluidray-render compare` prints the error JSON, that an image compared with itself has zero
# error, and that compare's own bad input gives one error line.
# Usage: expect_compare.sh BIN OUTDIR INPUT [RENDER ARGS...]
set -u
bin=$1 out=$2 input=$3
shift 3
rm -rf "$out" && mkdir -p "$out"
"$bin" "$input" "$@" --quiet --depth-out "$out/fast.exr" --stats "$out/fast.json" --out "$out/fast.png" || { echo "FAIL: fast render"; exit 1; }
"$bin" "$input" "$@" --quiet --reference --depth-out "$out/ref.exr" --out "$out/ref.png" || { echo "FAIL: reference render"; exit 1; }
"$bin" compare "$out/fast.exr" "$out/ref.exr" --stats "$out/fast.json" --out "$out/cmp.json" >"$out/cmp.stdout" || { echo "FAIL: compare"; exit 1; }
cat "$out/cmp.stdout"
for key in median p99 max mismatch_fraction both_hit h_avg; do
  grep -q "\"$key\":" "$out/cmp.stdout" || { echo "FAIL: compare output has no \"$key\""; exit 1; }
done
cmp -s "$out/cmp.stdout" "$out/cmp.json" || { echo "FAIL: --out differs from stdout"; exit 1; }
"$bin" compare "$out/fast.exr" "$out/fast.exr" --h-avg 0.04 >"$out/self.stdout" || { echo "FAIL: self compare"; exit 1; }
grep -q '"median": 0.0' "$out/self.stdout" && grep -q '"mismatch_fraction": 0.0' "$out/self.stdout" || {
  echo "FAIL: an image compared with itself has non-zero error"; cat "$out/self.stdout"; exit 1; }
"$bin" compare "$out/fast.exr" "$out/missing.exr" --h-avg 0.04 2>"$out/err.txt" && { echo "FAIL: missing file accepted"; exit 1; }
[ "$(wc -l <"$out/err.txt")" -eq 1 ] || { echo "FAIL: compare error is not one line"; cat "$out/err.txt"; exit 1; }
echo "ok"
