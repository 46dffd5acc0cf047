#!/usr/bin/env bash
# Long fuzzing runs by hand, with cargo-fuzz (libFuzzer + AddressSanitizer, nightly). CI
# does not run this: it runs the same target bodies on stable for a few seconds each
# (tests/fuzz_corpus.rs, part of `cargo test --workspace`).
#
#   tools/fuzz.sh [SECONDS] [TARGET...]
#
# Runs each target (default: all of them, one after another) until FUZZ_RUNS executions
# (default 1000000) or SECONDS (default 600), whichever comes first, with no allocation
# and no resident set over 256 MiB and 10 s at most per input. The committed corpus
# fuzz/corpus/<target> is read, never written: new inputs go to fuzz/work/<target>, logs
# to fuzz/work/<target>.log, crashes to fuzz/artifacts/<target>/. A summary line per
# target goes to fuzz/work/summary.txt. Installs the nightly toolchain (rustup) and
# cargo-fuzz when missing; where nightly cannot be had, it fuzzes on stable without
# AddressSanitizer (`-s none`: still coverage-guided, Rust's own checks still catch
# out-of-bounds and overflow). FUZZ_TARGET_DIR (default fuzz/target) is the build directory.
set -uo pipefail
cd "$(dirname "$0")/.."

seconds="${1:-600}"
shift || true
runs="${FUZZ_RUNS:-1000000}"
targets=("$@")
if [ ${#targets[@]} -eq 0 ]; then
    targets=(mcap_reader cdr_image mission_toml model_sidecar sunrgbd_files)
fi
target_dir="${FUZZ_TARGET_DIR:-$PWD/fuzz/target}"

toolchain=(+nightly)
sanitizer=()
if ! cargo +nightly --version >/dev/null 2>&1 &&
    ! rustup toolchain install nightly --profile minimal; then
    echo "fuzz.sh: no nightly toolchain: fuzzing on stable without AddressSanitizer" >&2
    toolchain=()
    sanitizer=(-s none)
fi
if ! cargo fuzz --version >/dev/null 2>&1; then
    cargo install cargo-fuzz --locked || exit 1
fi
# ASan keeps freed memory in quarantine (256 MiB by default), which would count against
# the 256 MiB resident limit as if the target held it.
export ASAN_OPTIONS="${ASAN_OPTIONS:-quarantine_size_mb=32}"

mkdir -p fuzz/work
summary=fuzz/work/summary.txt
: >"$summary"
failed=0
for t in "${targets[@]}"; do
    mkdir -p "fuzz/work/$t"
    log="fuzz/work/$t.log"
    echo "== $t: up to $runs runs or $seconds s (log: $log)"
    start=$SECONDS
    cargo "${toolchain[@]}" fuzz run "${sanitizer[@]}" --debug-assertions --target-dir "$target_dir" "$t" \
        "fuzz/work/$t" "fuzz/corpus/$t" -- \
        -runs="$runs" -max_total_time="$seconds" -timeout=10 \
        -rss_limit_mb=256 -malloc_limit_mb=256 -print_final_stats=1 >"$log" 2>&1
    rc=$?
    execs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' | tail -1)
    line="$t: rc $rc, ${execs:-?} executions in $((SECONDS - start)) s (with the build)"
    if [ $rc -ne 0 ]; then
        failed=1
        line="$line; FAILED: $(grep -m1 -E '^==[0-9]+==|ERROR: libFuzzer|panicked at' "$log")"
    fi
    echo "$line" | tee -a "$summary"
done
exit $failed
