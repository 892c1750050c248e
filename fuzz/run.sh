#!/usr/bin/env bash
# Runs every fuzz target for a bounded time: ./fuzz/run.sh [seconds per target, default 60].
# Needs the nightly toolchain; installs cargo-fuzz from crates.io when it is missing.
# New corpus entries go to fuzz/target/corpus/ (the committed seeds in fuzz/corpus/ stay as
# they are); a crashing input is copied to fuzz/regressions/<target>/, which
# tests/fuzz_regressions.rs replays in CI. Exits non-zero when any target crashed.
set -uo pipefail
cd "$(dirname "$0")"
seconds="${1:-60}"
command -v cargo-fuzz >/dev/null || cargo install cargo-fuzz --locked
failed=()
for target in obj gltf trajectory dataset weights; do
    work="target/corpus/$target"
    mkdir -p "$work" "regressions/$target"
    if ! cargo +nightly fuzz run "$target" "$work" "corpus/$target" -- \
        -max_total_time="$seconds" -max_len=65536 -rss_limit_mb=4096 -timeout=30; then
        failed+=("$target")
        for crash in artifacts/"$target"/*; do
            [ -f "$crash" ] && cp "$crash" "regressions/$target/"
        done
    fi
done
if [ "${#failed[@]}" -gt 0 ]; then
    echo "crashed: ${failed[*]} (inputs copied to fuzz/regressions/)" >&2
    exit 1
fi
echo "no crashes in ${seconds} s per target"
