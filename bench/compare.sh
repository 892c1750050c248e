#!/usr/bin/env bash
# Our networks against the same networks in PyTorch, on this machine, at one thread count.
#
#   bench/compare.sh [--threads N] [--quick] [--end-to-end] [--torch-padding edge|edge-cat|zeros]
#
# Installs PyTorch (PyPI's `torch`) into bench/.venv on first use, runs our criterion benches
# of the matching steps (release, Burn flex, RAYON_NUM_THREADS=N) and bench/torch_reference.py
# (torch.set_num_threads(N)), and prints one table: step, ours ms, torch ms, ratio, target.
# N defaults to the number of cores. --quick shortens both sides' measurement (noisier);
# --end-to-end adds the fast 120-frame generation (ours only, target <= 1 s) and the peak
# memory of `macs generate` (target <= 500 MB). --torch-padding picks how PyTorch pads the
# frames: edge (padding_mode="replicate", the default and what a PyTorch user writes),
# edge-cat (the same numbers via torch.cat, faster in PyTorch 2.15) or zeros (no padding op:
# a lower bound for PyTorch's time).
#
# Our side is the criterion benches themselves (traj_train_step, hand_train_step, networks),
# read back from criterion's estimates.json, so the numbers in the table are the numbers
# `cargo bench` reports, not a second implementation of the measurement.
set -euo pipefail

cd "$(dirname "$0")/.."
threads=$(nproc)
quick=0
end_to_end=0
torch_padding=edge
while [ $# -gt 0 ]; do
    case "$1" in
        --threads) threads="$2"; shift 2 ;;
        --quick) quick=1; shift ;;
        --end-to-end) end_to_end=1; shift ;;
        --torch-padding) torch_padding="$2"; shift 2 ;;
        -h|--help) sed -n '2,19p' "$0"; exit 0 ;;
        *) echo "unknown argument: $1 (see --help)" >&2; exit 2 ;;
    esac
done

venv=bench/.venv
if ! "$venv/bin/python" -c 'import torch' 2>/dev/null; then
    echo "== installing torch into $venv (first run; the PyPI wheel is large)" >&2
    python3 -m venv "$venv"
    "$venv/bin/pip" install --quiet --upgrade pip
    "$venv/bin/pip" install --quiet torch numpy
fi

target_dir=${CARGO_TARGET_DIR:-target}
case "$target_dir" in /*) ;; *) target_dir="$PWD/$target_dir" ;; esac
# Absolute: cargo runs each bench in its own package's folder.
export CRITERION_HOME="$target_dir/criterion-compare"
rm -rf "$CRITERION_HOME"
mkdir -p "$CRITERION_HOME"
out="$CRITERION_HOME/torch.jsonl"

if [ "$quick" = 1 ]; then
    criterion_args=(--warm-up-time 1 --measurement-time 3 --noplot)
    torch_args=(--repeats 5 --min-seconds 1)
else
    criterion_args=(--warm-up-time 2 --measurement-time 10 --noplot)
    torch_args=(--repeats 10 --min-seconds 3)
fi

echo "== ours: Burn flex, RAYON_NUM_THREADS=$threads" >&2
RAYON_NUM_THREADS=$threads cargo bench --workspace \
    --bench traj_train_step --bench hand_train_step --bench networks -- \
    "${criterion_args[@]}" 'train_step_batch32|train_step_temporal1d|sample_step' >&2

echo "== theirs: PyTorch CPU, $threads threads" >&2
"$venv/bin/python" bench/torch_reference.py --threads "$threads" --padding "$torch_padding" \
    "${torch_args[@]}" | tee "$out" >&2

if [ "$end_to_end" = 1 ]; then
    echo "== ours: end to end, fast sampler" >&2
    RAYON_NUM_THREADS=$threads cargo bench --workspace --bench pipeline -- \
        "${criterion_args[@]}" 'clip_120_frames_fast$' >&2
    cargo build --workspace --release --bin macs >&2
    scratch=$(mktemp -d)
    RAYON_NUM_THREADS=$threads /usr/bin/time -f '%M' -o "$CRITERION_HOME/generate_rss_kb" \
        "$target_dir/release/macs" generate --mass 2 --action lift --out "$scratch/clip.glb" >&2
    rm -rf "$scratch"
fi

"$venv/bin/python" bench/report.py "$CRITERION_HOME" "$out" "$threads"
