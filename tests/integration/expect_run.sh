#!/usr/bin/env bash
# Runs one command (usually mpirun ... fluidray-mock-solver) and checks what ctest alone cannot:
# the exact exit status (a crash under mpirun is a different status, not "a failure" that a
# WILL_FAIL test accepts), its output (the solver exits 0 even when every render failed, so the
# `done` line's failure count must be read), and the frames it wrote (image_check frames).
# Usage: expect_run.sh STATUS [CHECK...] -- COMMAND...
#   --stdout REGEX        some stdout line matches (grep -E)
#   --stderr REGEX        some stderr line matches
#   --no-stderr REGEX     no stderr line matches
#   --frames IMAGE_CHECK DIR W H MIN_FLUID STEPS   DIR holds exactly the frames of STEPS
#                         (comma-separated), each W x H with MIN_FLUID fluid pixels, and a
#                         stats.jsonl line for each (see image_check)
#   --no-frames DIR       DIR holds no frame and no stats.jsonl
#   --stats DIR TEXT      DIR/stats.jsonl has lines and every one contains TEXT (grep -F)
set -u
status=$1
shift
checks=()
while [ $# -gt 0 ] && [ "$1" != "--" ]; do checks+=("$1"); shift; done
[ $# -gt 0 ] || { echo "expect_run.sh: no -- COMMAND"; exit 2; }
shift
log=$(mktemp -d)
trap 'rm -rf "$log"' EXIT
"$@" >"$log/stdout" 2>"$log/stderr"
rc=$?
echo "--- stdout"; cat "$log/stdout"; echo "--- stderr"; cat "$log/stderr"; echo "--- exit $rc"
fail=0
[ "$rc" -eq "$status" ] || { echo "FAIL: exit status $rc, expected $status"; fail=1; }
set -- "${checks[@]}"
while [ $# -gt 0 ]; do
  case $1 in
    --stdout) grep -qE -- "$2" "$log/stdout" || { echo "FAIL: no stdout line matches '$2'"; fail=1; }; shift 2 ;;
    --stderr) grep -qE -- "$2" "$log/stderr" || { echo "FAIL: no stderr line matches '$2'"; fail=1; }; shift 2 ;;
    --no-stderr) grep -qE -- "$2" "$log/stderr" && { echo "FAIL: a stderr line matches '$2'"; fail=1; }; shift 2 ;;
    --frames)
      IFS=',' read -r -a steps <<<"$7"
      "$2" frames "$3" "$4" "$5" "$6" "${steps[@]}" || fail=1
      shift 7 ;;
    --stats)
      lines=$(grep -c '' "$2/stats.jsonl" 2>/dev/null); lines=${lines:-0}
      with=$(grep -cF -- "$3" "$2/stats.jsonl" 2>/dev/null); with=${with:-0}
      if [ "$lines" -eq 0 ] || [ "$with" -ne "$lines" ]; then
        echo "FAIL: $with of $lines lines of $2/stats.jsonl contain '$3'"; fail=1
      fi
      shift 3 ;;
    --no-frames)
      if ls "$2"/frame_*.png "$2"/stats.jsonl >/dev/null 2>&1; then echo "FAIL: $2 holds frames"; fail=1; fi
      shift 2 ;;
    *) echo "expect_run.sh: unknown check '$1'"; exit 2 ;;
  esac
done
[ "$fail" -eq 0 ] && echo "ok"
exit $fail
