#!/usr/bin/env bash
# Runs fuzz targets for a bounded time each:
#     ./fuzz/run.sh [seconds per target, default 60] [--merge] [target ...]
# with every target when none is named.
# Needs the nightly toolchain; installs cargo-fuzz from crates.io when it is missing.
# New corpus entries go to fuzz/target/corpus/; with --merge, those that reach code the
# committed corpus (fuzz/corpus/) does not are then added to it (libFuzzer's -merge=1), to be
# committed. A crashing input is copied to fuzz/regressions/<target>/. tests/fuzz_regressions.rs
# replays both folders in CI. Exits non-zero when any target crashed.
set -uo pipefail
cd "$(dirname "$0")"
seconds=60
merge=0
targets=()
for arg in "$@"; do
    case "$arg" in
        --merge) merge=1 ;;
        *[!0-9]*) targets+=("$arg") ;;
        *) seconds="$arg" ;;
    esac
done
[ "${#targets[@]}" -gt 0 ] || targets=(obj gltf trajectory dataset weights record rig)
command -v cargo-fuzz >/dev/null || cargo install cargo-fuzz --locked
failed=()
# libFuzzer cuts longer inputs to this; the rig seed (two skinned hands) is 165 kB.
max_len() { [ "$1" = rig ] && echo 262144 || echo 65536; }
for target in "${targets[@]}"; do
    work="target/corpus/$target"
    mkdir -p "$work" "regressions/$target"
    if ! cargo +nightly fuzz run "$target" "$work" "corpus/$target" -- \
        -max_total_time="$seconds" -max_len="$(max_len "$target")" -rss_limit_mb=4096 -timeout=30; then
        failed+=("$target")
        for crash in artifacts/"$target"/*; do
            [ -f "$crash" ] && cp "$crash" "regressions/$target/"
        done
    fi
done
if [ "$merge" = 1 ]; then
    for target in "${targets[@]}"; do
        cargo +nightly fuzz run "$target" "corpus/$target" "target/corpus/$target" -- \
            -merge=1 -max_len="$(max_len "$target")" -rss_limit_mb=4096 -timeout=30
    done
fi
if [ "${#failed[@]}" -gt 0 ]; then
    echo "crashed: ${failed[*]} (inputs copied to fuzz/regressions/)" >&2
    exit 1
fi
echo "no crashes in ${seconds} s per target"
