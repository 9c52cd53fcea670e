#!/usr/bin/env bash
# Runs fluidray-render on bad input and checks the contract of docs/CLI.md "Errors": exactly the
# expected exit status (2 bad command line, 1 bad input or failure; never a signal), exactly one
# line on stdout+stderr, on stderr, "fluidray-render: error: ..." holding every expected fragment,
# and no file at all left in the output folder (not even a hidden temporary one).
# Usage: expect_error.sh BIN OUTDIR STATUS FRAGMENTS [ARGS...]
#   FRAGMENTS: fixed strings joined by '&', each must appear in the message.
#   "@OUT@" in ARGS is replaced by OUTDIR. With FSIZE_LIMIT_KB set, the program runs under
#   `ulimit -f` with SIGXFSZ ignored, so that writes beyond the limit fail (late write errors).
set -u
bin=$1 out=$2 status=$3 fragments=$4
shift 4
rm -rf "$out" && mkdir -p "$out"
args=()
for a in "$@"; do args+=("${a//@OUT@/$out}"); done
if [ -n "${FSIZE_LIMIT_KB:-}" ]; then
  (ulimit -f "$FSIZE_LIMIT_KB" && trap '' XFSZ && exec "$bin" "${args[@]}") >"$out.stdout" 2>"$out.stderr"
else
  "$bin" "${args[@]}" >"$out.stdout" 2>"$out.stderr"
fi
rc=$?
echo "exit $rc; stderr: $(cat "$out.stderr")"
fail=0
if [ "$rc" -ne "$status" ]; then echo "FAIL: exit status $rc, expected $status"; fail=1; fi
lines=$(wc -l <"$out.stderr")
if [ "$lines" -ne 1 ]; then echo "FAIL: stderr has $lines lines, expected 1"; fail=1; fi
if [ -s "$out.stdout" ]; then echo "FAIL: stdout is not empty:"; cat "$out.stdout"; fail=1; fi
if ! grep -q '^fluidray-render: error: ' "$out.stderr"; then
  echo "FAIL: stderr does not start with 'fluidray-render: error: '"; fail=1
fi
IFS='&' read -r -a parts <<<"$fragments"
for f in "${parts[@]}"; do
  if ! grep -qF -- "$f" "$out.stderr"; then echo "FAIL: the message does not name '$f'"; fail=1; fi
done
if [ -n "$(ls -A "$out")" ]; then echo "FAIL: output left behind:"; ls -lA "$out"; fail=1; fi
[ "$fail" -eq 0 ] && echo "ok"
exit $fail
