#!/bin/sh
# Does every plan request return? Six regrasps (the four benchmark cases of benches/planner.rs
# and two of the survey's) at eight friction coefficients, each on one thread under a time
# limit; prints each run's wall time and how many ran past the limit (exit 1 if any did).
# Written for the `quadprog` feature, whose solver has no iteration limit (docs/planner.md, "The
# `quadprog` feature"):
#
#   cargo build --release --features quadprog && cp target/release/slidegrasp /tmp/sg-qp
#   cargo build --release            # target/release is the default build again
#   scripts/quadprog-stress.sh /tmp/sg-qp [LIMIT_S]
set -u
BIN=${1:?usage: quadprog-stress.sh BINARY [LIMIT_S]}
LIMIT=${2:-60}
late=0
runs=0
for c in "-0.011,-0.022,164 0,0,180" "0,0,180 0.015,0,180" "0,0,180 0,0,200" \
    "0.01,0.005,170 -0.005,0.01,185" "0.005,-0.01,175 -0.004,0.006,183" \
    "-0.008,0.012,190 0.002,0.0,180"; do
    set -- $c
    for mu in 0.16 0.3 0.5 1 1.5 2 3 5; do
        start=$(date +%s.%N)
        RAYON_NUM_THREADS=1 timeout "$LIMIT" "$BIN" plan --init="$1" --goal="$2" --mu "$mu" \
            >/dev/null 2>&1
        rc=$?
        secs=$(awk "BEGIN { print $(date +%s.%N) - $start }")
        runs=$((runs + 1))
        if [ "$rc" -eq 124 ]; then
            late=$((late + 1))
            echo "$1 -> $2 mu $mu: past ${LIMIT} s"
        else
            echo "$1 -> $2 mu $mu: ${secs} s (exit $rc)"
        fi
    done
done
echo "$late of $runs runs past ${LIMIT} s"
[ "$late" -eq 0 ]
