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
# compare's own errors: (status, fragment, args); one line on stderr each, nothing on stdout.
expect() {
  local status=$1 fragment=$2
  shift 2
  "$bin" compare "$@" >"$out/err.stdout" 2>"$out/err.txt"
  local rc=$?
  echo "compare $*: exit $rc: $(cat "$out/err.txt")"
  [ "$rc" -eq "$status" ] || { echo "FAIL: exit status $rc, expected $status"; exit 1; }
  [ "$(wc -l <"$out/err.txt")" -eq 1 ] || { echo "FAIL: compare error is not one line"; exit 1; }
  [ -s "$out/err.stdout" ] && { echo "FAIL: stdout is not empty"; exit 1; }
  grep -qF -- "$fragment" "$out/err.txt" || { echo "FAIL: the message does not name '$fragment'"; exit 1; }
}
echo '{"h_avg": -1}' >"$out/bad_stats.json"
small=()
for a in "$@"; do
  case "${small[-1]:-}" in --width|--height) a=$((a / 2)) ;; esac
  small+=("$a")
done
"$bin" "$input" "${small[@]}" --quiet --depth-out "$out/small.exr" || { echo "FAIL: small render"; exit 1; }
expect 1 "missing.exr" "$out/fast.exr" "$out/missing.exr" --h-avg 0.04
expect 1 "images differ in size" "$out/fast.exr" "$out/small.exr" --h-avg 0.04
expect 1 "bad_stats.json: h_avg must be a positive number" "$out/fast.exr" "$out/ref.exr" --stats "$out/bad_stats.json"
expect 1 "missing_stats.json: cannot open" "$out/fast.exr" "$out/ref.exr" --stats "$out/missing_stats.json"
expect 2 "--h-avg must be a positive number" "$out/fast.exr" "$out/ref.exr" --h-avg 0
expect 2 "either --h-avg or --stats" "$out/fast.exr" "$out/ref.exr" --h-avg 1 --stats "$out/fast.json"
expect 2 "B.exr is required" "$out/fast.exr"
echo "ok"
