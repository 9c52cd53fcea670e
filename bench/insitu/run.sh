#!/usr/bin/env bash
# In-situ benchmark: the mock SPH solver rendering itself through the C ABI; the driver and
# its settings (env SIZES, RANKS, LISTS, STEPS, EVERY, WIDTH, HEIGHT, MODE, REPEAT, THREADS,
# OUT) are in run.py. Usage: bench/insitu/run.sh [BUILD_DIR]
set -euo pipefail
exec /usr/bin/python3 "$(dirname "$0")/run.py" "$@"
