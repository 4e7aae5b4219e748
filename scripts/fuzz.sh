#!/bin/sh
# Runs each cargo-fuzz target of fuzz/ for a fixed number of executions and
# prints how many ran, how long they took and whether anything was found;
# figures in BENCHMARKS.md ("Fuzzing"). Not part of CI, which keeps the
# proptest suite.
#
#   scripts/fuzz.sh [READ_RUNS [EVALUATE_RUNS [SOLVE_RUNS]]]
#
# Needs `cargo install cargo-fuzz`. cargo-fuzz passes nightly-only flags to
# rustc (the sanitizer and coverage instrumentation); RUSTC_BOOTSTRAP=1 lets
# a stable toolchain accept them, so no nightly toolchain is needed.
# The working corpus (fuzz/corpus/, not committed) starts from the bundled
# examples and the committed seeds in fuzz/seeds/: a session document and a
# generated problem for read_files, and a few generator settings (the bytes
# that fuzz/src/lib.rs reads) for the others. A failing input is written to fuzz/artifacts/TARGET/.
set -u
READ_RUNS=${1:-200000}
EVALUATE_RUNS=${2:-5000}
SOLVE_RUNS=${3:-5000}
cd "$(dirname "$0")/../fuzz" || exit 1
export RUSTC_BOOTSTRAP=1
cargo fuzz build -O || exit 1
status=0
printf 'target\truns\tseconds\tresult\n'
for spec in "read_files $READ_RUNS" "evaluate $EVALUATE_RUNS" "solve $SOLVE_RUNS"; do
    set -- $spec
    target=$1 runs=$2
    mkdir -p "corpus/$target"
    cp "seeds/$target"/* "corpus/$target/"
    if [ "$target" = read_files ]; then cp ../examples/*.json "corpus/$target/"; fi
    start=$(date +%s)
    if cargo fuzz run -O "$target" "corpus/$target" -- -runs="$runs" >"corpus/$target.log" 2>&1; then
        result=clean
    else
        result="FAILED (see fuzz/corpus/$target.log and fuzz/artifacts/$target/)"
        status=1
    fi
    done_runs=$(grep -o 'Done [0-9]* runs' "corpus/$target.log" | grep -o '[0-9]*')
    printf '%s\t%s\t%s\t%s\n' "$target" "${done_runs:--}" $(($(date +%s) - start)) "$result"
done
exit $status
