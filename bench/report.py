#!/usr/bin/env python3
"""The table of bench/compare.sh: our criterion medians beside torch_reference.py's.

    report.py CRITERION_HOME TORCH_JSONL THREADS

Reads `<CRITERION_HOME>/<group>/<bench>/new/estimates.json` (criterion's median, ns) and the
JSON lines of torch_reference.py; prints a Markdown table and one JSON line per step.
"""

import json
import os
import sys

# (step as torch_reference.py names it, criterion's path of ours, target ratio or None)
STEPS = [
    ("traj_diff/train_step_b32", "traj_diff/train_step_batch32_120frames", 1.5),
    ("traj_diff/sample_step_b1", "traj_diff/sample_step/b1", 1.0),
    ("traj_diff/sample_step_b16", "traj_diff/sample_step/b16", 1.0),
    ("hand_diff/train_step_b32", "hand_diff/train_step_temporal1d_c128_batch32_120frames", 1.5),
    ("hand_diff/sample_step_b1", "hand_diff/sample_step/b1", 1.0),
    ("hand_diff/sample_step_b16", "hand_diff/sample_step/b16", 1.0),
]
# Ours only, with an absolute target in ms.
ABSOLUTE = [
    ("pipeline/clip_120_frames_fast", "pipeline/clip_120_frames_fast", 1000.0),
]


def criterion_ms(home, path):
    estimates = os.path.join(home, path, "new", "estimates.json")
    try:
        with open(estimates) as f:
            return json.load(f)["median"]["point_estimate"] / 1e6
    except (OSError, KeyError, ValueError):
        return None


def main():
    home, torch_jsonl, threads = sys.argv[1], sys.argv[2], sys.argv[3]
    theirs, info, params = {}, {}, {}
    with open(torch_jsonl) as f:
        for line in f:
            record = json.loads(line)
            if record["kind"] == "time":
                theirs[record["name"]] = record["median_ms"]
            elif record["kind"] == "params":
                params[record["name"]] = record["params"]
            elif record["kind"] == "info":
                info = record
    fmt = lambda v: "—" if v is None else f"{v:,.1f}"
    print()
    print(f"threads: {threads}; torch {info.get('torch', '?')} ({info.get('cpu_capability', '?')}); "
          f"torch parameters: " + ", ".join(f"{k} {v:,}" for k, v in params.items()))
    print()
    print("| step | ours (ms) | torch (ms) | ratio | target | met |")
    print("|---|---|---|---|---|---|")
    rows = []
    for name, ours_path, target in STEPS:
        ours, torch_ms = criterion_ms(home, ours_path), theirs.get(name)
        ratio = ours / torch_ms if ours is not None and torch_ms else None
        met = "—" if ratio is None else ("yes" if ratio <= target else "no")
        print(f"| {name} | {fmt(ours)} | {fmt(torch_ms)} | "
              f"{'—' if ratio is None else f'{ratio:.2f}x'} | <= {target}x | {met} |")
        rows.append({"name": name, "ours_ms": ours, "torch_ms": torch_ms, "ratio": ratio,
                     "target_ratio": target})
    for name, ours_path, target_ms in ABSOLUTE:
        ours = criterion_ms(home, ours_path)
        if ours is None:
            continue
        met = "yes" if ours <= target_ms else "no"
        print(f"| {name} | {fmt(ours)} | — | — | <= {target_ms:.0f} ms | {met} |")
        rows.append({"name": name, "ours_ms": ours, "target_ms": target_ms})
    rss = os.path.join(home, "generate_rss_kb")
    if os.path.exists(rss):
        with open(rss) as f:
            mb = int(f.read().split()[-1]) / 1024
        print(f"| macs generate peak RSS | {mb:,.0f} MB | — | — | <= 500 MB | "
              f"{'yes' if mb <= 500 else 'no'} |")
        rows.append({"name": "generate_peak_rss_mb", "ours": mb, "target": 500})
    print()
    for row in rows:
        print(json.dumps(row))


if __name__ == "__main__":
    main()
