#!/bin/sh
# Evaluates a chain of JOBS jobs on two agents (default 200,000) with every
# method, recording wall time, peak memory (maximum resident set size, from
# GNU time) and the exit status; figures in BENCHMARKS.md ("Evaluation at the
# edges"). Each run is limited to LIMIT seconds (default 600).
set -u
JOBS=${1:-200000}
LIMIT=${LIMIT:-600}
DIR=$(mktemp -d)
trap 'rm -rf "$DIR"' EXIT
cargo build --release -q -p proficio-cli
cargo run --release -q -p proficio --example long_chain -- "$JOBS" "$DIR"
BIN=target/release/proficio
printf 'method\tseconds\tpeak_mib\tstatus\tmakespan.quantile\n'
for method in bound bound-paper clark grid-bound quadrature montecarlo mean; do
    timeout "$LIMIT" /usr/bin/time -f '%e %M' -o "$DIR/time" \
        "$BIN" evaluate "$DIR/chain.json" "$DIR/chain.schedule.json" --method "$method" \
        >"$DIR/out.json" 2>"$DIR/err.txt"
    status=$?
    # GNU time puts "Command exited with non-zero status" first when it did.
    read -r seconds kib <<EOT
$(tail -n 1 "$DIR/time" 2>/dev/null)
EOT
    case "$kib" in '' | *[!0-9]*) seconds=-; kib=0 ;; esac
    quantile=$(grep -o '"quantile": [^,]*' "$DIR/out.json" | head -n 1 | cut -d' ' -f2)
    printf '%s\t%s\t%d\t%s\t%s\n' "$method" "$seconds" $((kib / 1024)) "$status" "${quantile:--}"
    if [ "$status" -ne 0 ]; then sed 's/^/    /' "$DIR/err.txt"; fi
done
