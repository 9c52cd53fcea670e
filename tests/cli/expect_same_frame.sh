#!/usr/bin/env bash
# Renders two inputs that hold the same frame (e.g. one shifted 1e7 from the origin) with the
# same options and checks that the images agree: the depth error from `fluidray-render compare`
# (units of h_avg) and the PNG difference from image_check stay under the given bounds.
# Usage: expect_same_frame.sh BIN IMAGE_CHECK OUTDIR A B MEDIAN P99 MAX MISMATCH MAX_CHANNEL
#        MAX_PIXELS [RENDER ARGS...]
set -u
bin=$1 check=$2 out=$3 a=$4 b=$5 median=$6 p99=$7 max=$8 mismatch=$9 channel=${10} pixels=${11}
shift 11
rm -rf "$out" && mkdir -p "$out"
for x in a b; do
  input=$a; [ "$x" = b ] && input=$b
  "$bin" "$input" "$@" --quiet --out "$out/$x.png" --depth-out "$out/$x.exr" --stats "$out/$x.json" ||
    { echo "FAIL: rendering $input"; exit 1; }
done
"$bin" compare "$out/a.exr" "$out/b.exr" --stats "$out/b.json" >"$out/cmp.json" ||
  { echo "FAIL: compare"; exit 1; }
cat "$out/cmp.json"
/usr/bin/python3 - "$out/cmp.json" "$median" "$p99" "$max" "$mismatch" <<'PY' || exit 1
import json, sys
r = json.load(open(sys.argv[1]))
bounds = dict(zip(("median", "p99", "max", "mismatch_fraction"), map(float, sys.argv[2:6])))
bad = [f"{k} {r[k]} > {v}" for k, v in bounds.items() if not r[k] <= v]
if r["both_hit"] == 0:
    bad.append("no pixel hit in both images")
if bad:
    print("FAIL: " + "; ".join(bad))
    sys.exit(1)
PY
"$check" diff "$out/a.png" "$out/b.png" "$channel" "$pixels" || exit 1
echo "ok"
