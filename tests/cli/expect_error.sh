#!/usr/bin/env bash
# Runs fluidray-render on bad input and checks the contract of SPEC "Offline command line":
# non-zero exit (not a signal), exactly one line on stderr starting "fluidray-render: error:",
# and no file at all written to the output folder (not even a temporary one).
# Usage: expect_error.sh BIN OUTDIR [ARGS...]; "@OUT@" in ARGS is replaced by OUTDIR.
set -u
bin=$1 out=$2
shift 2
rm -rf "$out" && mkdir -p "$out"
args=()
for a in "$@"; do args+=("${a//@OUT@/$out}"); done
"$bin" "${args[@]}" >"$out.stdout" 2>"$out.stderr"
rc=$?
lines=$(wc -l <"$out.stderr")
echo "exit $rc; stderr: $(cat "$out.stderr")"
if [ "$rc" -eq 0 ]; then echo "FAIL: exit status 0 on bad input"; exit 1; fi
if [ "$rc" -ge 128 ]; then echo "FAIL: killed by a signal (crash), status $rc"; exit 1; fi
if [ "$lines" -ne 1 ]; then echo "FAIL: stderr has $lines lines, expected 1"; exit 1; fi
if ! grep -q '^fluidray-render: error: ' "$out.stderr"; then echo "FAIL: stderr does not start with 'fluidray-render: error: '"; exit 1; fi
if [ -n "$(ls -A "$out")" ]; then echo "FAIL: output written:"; ls -lA "$out"; exit 1; fi
echo "ok"
