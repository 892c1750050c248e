#!/usr/bin/env python3
"""PyTorch (CPU) twins of MACS-rs's TrajDiff and HandDiff (Temporal1d), for timing only.

The networks here are written from the Rust model code, not from any other implementation:

- `UNet1d` mirrors `crates/macs-core/src/nets/unet1d.rs` (two levels C, 2C, a middle block,
  nearest x2 up-sampling cut to the skip's length, concatenated skips, GroupNorm -> SiLU ->
  k = 3 output convolution);
- `ResBlock` mirrors `residual1d.rs` (GroupNorm -> SiLU -> conv k3, + Linear(SiLU(e)) per
  channel, GroupNorm -> SiLU -> conv k3, 1x1 shortcut when the width changes; TrajDiff's
  blocks since v4 scale and shift instead: GroupNorm(h) * (1 + s) + b, with s and b from one
  Linear(SiLU(e)) of twice the width);
- `StepConditionEmbedding` mirrors `embedding.rs` (sinusoid of width C -> Linear 4C -> SiLU ->
  Linear 4C, plus Linear(7 -> 4C) of the condition);
- the losses mirror `traj_loss.rs` / `hand_loss.rs` / `motion_terms.rs` (L_simple + lambda_geo(t)
  (rec + 5 vel + 5 acc + ref / 10 blen), per-item means), the x0-predicting objective and
  edge ("replicate") frame padding of the shipped configs (`assets/weights/*/config.json`).

Weights are random (PyTorch's default init); only shapes and operations matter for time.
It prints one JSON object per line: the parameter count of each network (to check against
ours: TrajDiff 925 205, HandDiff Temporal1d C = 128: 3 232 510) and the median time of each
measured step. `bench/compare.sh` runs it beside our criterion benches.
"""

import argparse
import json
import math
import statistics
import time

import torch
import torch.nn as nn
import torch.nn.functional as F

FRAMES = 120
TRAIN_BATCH = 32
CONDITION_DIM = 7
TRAJ_CHANNELS = 21
HAND_CHANNELS = 126
MAX_PERIOD = 10_000.0
# One hand's MediaPipe tree: the parent of keypoints 1..20 (hand_loss.rs).
HAND_PARENTS = [0, 1, 2, 3, 0, 5, 6, 7, 0, 9, 10, 11, 0, 13, 14, 15, 0, 17, 18, 19]
BONES = [(21 * h + k + 1, 21 * h + p) for h in range(2) for k, p in enumerate(HAND_PARENTS)]
REF_PAIRS = [(i, j) for i in range(6) for j in range(i + 1, 6)]


class EdgeConv1d(nn.Conv1d):
    """Edge padding as two concatenated edge frames and an unpadded convolution: the same
    result as padding_mode="replicate", without ATen's replication_pad1d kernel."""

    def forward(self, x):
        x = torch.cat([x[:, :, :1], x, x[:, :, -1:]], 2)
        return F.conv1d(x, self.weight, self.bias, self.stride)


def conv3(cin, cout, padding, stride=1):
    """A k = 3 convolution that keeps the frame count (or halves it at stride 2).

    padding: "zeros"; "edge" (padding_mode="replicate", what a PyTorch user writes);
    "edge-cat" (EdgeConv1d)."""
    if padding == "edge-cat":
        return EdgeConv1d(cin, cout, 3, stride=stride, padding=0)
    mode = "replicate" if padding == "edge" else "zeros"
    return nn.Conv1d(cin, cout, 3, stride=stride, padding=1, padding_mode=mode)


def timestep_embedding(t, dim):
    """[batch, dim]: sin(t w_k) then cos(t w_k), w_k = 10000^(-k/half) (embedding.rs)."""
    half = dim // 2
    k = torch.arange(half, dtype=torch.float64)
    freqs = torch.exp(-math.log(MAX_PERIOD) * k / half)
    args = t.to(torch.float64)[:, None] * freqs[None, :]
    out = torch.cat([torch.sin(args), torch.cos(args)], dim=1)
    if dim % 2 == 1:
        out = F.pad(out, (0, 1))
    return out.to(torch.float32)


class StepConditionEmbedding(nn.Module):
    def __init__(self, sinusoid_dim, dim):
        super().__init__()
        self.sinusoid_dim = sinusoid_dim
        self.time_hidden = nn.Linear(sinusoid_dim, dim)
        self.time_out = nn.Linear(dim, dim)
        self.condition = nn.Linear(CONDITION_DIM, dim)

    def forward(self, t, condition):
        s = timestep_embedding(t, self.sinusoid_dim)  # [batch, C]
        time = self.time_out(F.silu(self.time_hidden(s)))  # [batch, 4C]
        return time + self.condition(condition)  # [batch, 4C]


class ResBlock(nn.Module):
    def __init__(self, cin, cout, emb, groups, padding, scale_shift):
        super().__init__()
        self.norm_in = nn.GroupNorm(groups, cin)
        self.conv_in = conv3(cin, cout, padding)
        self.scale_shift = scale_shift
        self.embedding = nn.Linear(emb, 2 * cout if scale_shift else cout)
        self.norm_out = nn.GroupNorm(groups, cout)
        self.conv_out = conv3(cout, cout, padding)
        self.shortcut = nn.Conv1d(cin, cout, 1) if cin != cout else None

    def forward(self, x, e):
        h = self.conv_in(F.silu(self.norm_in(x)))  # [batch, out, L]
        projected = self.embedding(F.silu(e))[:, :, None]  # [batch, out or 2 out, 1]
        if self.scale_shift:
            scale, shift = projected.chunk(2, dim=1)  # [batch, out, 1] each
            h = self.norm_out(h)
            h = h * scale + h + shift  # [batch, out, L]
        else:
            h = self.norm_out(h + projected)  # [batch, out, L]
        h = self.conv_out(F.silu(h))  # [batch, out, L]
        skip = self.shortcut(x) if self.shortcut is not None else x
        return h + skip


def upsample_to(x, skip):
    """Nearest x2 along the frames, cut to the skip's frame count (upsample.rs)."""
    return x.repeat_interleave(2, dim=2)[:, :, : skip.shape[2]]


class UNet1d(nn.Module):
    def __init__(self, cin, cout, c, groups=8, padding="edge", scale_shift=False):
        super().__init__()
        e = 4 * c
        block = lambda i, o: ResBlock(i, o, e, groups, padding, scale_shift)  # noqa: E731
        self.embedding = StepConditionEmbedding(c, e)
        self.input = conv3(cin, c, padding)
        self.level0 = block(c, c)
        self.down0 = conv3(c, c, padding, stride=2)
        self.level1 = block(c, 2 * c)
        self.down1 = conv3(2 * c, 2 * c, padding, stride=2)
        self.middle = block(2 * c, 2 * c)
        self.up_conv1 = conv3(2 * c, 2 * c, padding)
        self.up1 = block(4 * c, 2 * c)
        self.up_conv0 = conv3(2 * c, c, padding)
        self.up0 = block(2 * c, c)
        self.out_norm = nn.GroupNorm(groups, c)
        self.output = conv3(c, cout, padding)

    def forward(self, x, t, condition):
        e = self.embedding(t, condition)  # [batch, 4C]
        h = self.input(x)  # [batch, C, L]
        skip0 = self.level0(h, e)  # [batch, C, L]
        skip1 = self.level1(self.down0(skip0), e)  # [batch, 2C, L/2]
        h = self.middle(self.down1(skip1), e)  # [batch, 2C, L/4]
        h = torch.cat([self.up_conv1(upsample_to(h, skip1)), skip1], 1)  # [batch, 4C, L/2]
        h = self.up1(h, e)  # [batch, 2C, L/2]
        h = torch.cat([self.up_conv0(upsample_to(h, skip0)), skip0], 1)  # [batch, 2C, L]
        h = self.up0(h, e)  # [batch, C, L]
        return self.output(F.silu(self.out_norm(h)))  # [batch, cout, L]


class TrajDiff(nn.Module):
    def __init__(self, c=64, padding="edge"):
        super().__init__()
        self.unet = UNet1d(TRAJ_CHANNELS, TRAJ_CHANNELS, c, padding=padding, scale_shift=True)

    def forward(self, x_t, t, condition, _trajectory=None):
        return self.unet(x_t, t, condition)


class HandDiff(nn.Module):
    """The Temporal1d architecture: keypoints and trajectory as one 147-channel signal."""

    def __init__(self, c=128, padding="edge"):
        super().__init__()
        self.unet = UNet1d(HAND_CHANNELS + TRAJ_CHANNELS, HAND_CHANNELS, c, padding=padding)

    def forward(self, x_t, t, condition, trajectory):
        return self.unet(torch.cat([x_t, trajectory], 1), t, condition)


def linear_alpha_bar(steps):
    betas = torch.linspace(1e-4, 0.02, steps, dtype=torch.float64)
    return torch.cumprod(1.0 - betas, 0)


def per_item_mse(a, b):
    return (a - b).square().reshape(a.shape[0], -1).mean(1)


def difference(x):
    return x[:, :, 1:] - x[:, :, :-1]


def motion_terms(x0_hat, x0):
    vh, v = difference(x0_hat), difference(x0)
    return per_item_mse(x0_hat, x0), per_item_mse(vh, v), per_item_mse(difference(vh), difference(v))


def point_distances(points, pairs):
    """[batch, points, 3, frames] -> [batch, pairs, frames]: sqrt(|a - b|^2 + 1e-8)."""
    a = points[:, [p[0] for p in pairs]]
    b = points[:, [p[1] for p in pairs]]
    return ((a - b).square().sum(2) + 1e-8).sqrt()


def geo_weights(t, steps):
    return 10.0 / torch.exp(10.0 * (t.to(torch.float32) + 1) / steps)


def traj_loss(out, x0, t, steps):
    # x0-predicting model: the output is x0_hat and L_simple is its MSE (traj_loss.rs).
    simple = per_item_mse(out, x0)
    rec, vel, acc = motion_terms(out, x0)
    b, _, f = x0.shape
    vh, v = out[:, 3:21].reshape(b, 6, 3, f), x0[:, 3:21].reshape(b, 6, 3, f)
    ref_pos = per_item_mse(vh, v)
    ref_dist = per_item_mse(point_distances(vh, REF_PAIRS), point_distances(v, REF_PAIRS))
    geometric = rec + 5 * vel + 5 * acc + (ref_pos + ref_dist)
    return (simple + geometric * geo_weights(t, steps)).mean()


def hand_loss(out, x0, t, steps):
    simple = per_item_mse(out, x0)
    rec, vel, acc = motion_terms(out, x0)
    b, _, f = x0.shape
    ph, p = out.reshape(b, 42, 3, f), x0.reshape(b, 42, 3, f)
    blen = per_item_mse(point_distances(ph, BONES), point_distances(p, BONES))
    geometric = rec + 5 * vel + 5 * acc + 10 * blen
    return (simple + geometric * geo_weights(t, steps)).mean()


class Case:
    """One network with its data shapes, diffusion length and loss."""

    def __init__(self, name, model, channels, steps, loss):
        self.name, self.model, self.channels, self.steps, self.loss = name, model, channels, steps, loss
        self.alpha_bar = linear_alpha_bar(steps).to(torch.float32)

    def inputs(self, batch, gen):
        x0 = torch.randn(batch, self.channels, FRAMES, generator=gen)
        trajectory = torch.randn(batch, TRAJ_CHANNELS, FRAMES, generator=gen)
        condition = torch.zeros(batch, CONDITION_DIM)
        condition[:, 0] = 0.3  # log10 mass
        condition[:, 3] = 1.0  # an action one-hot
        return x0, trajectory, condition

    def train_step(self, optimizer, x0, trajectory, condition, gen):
        """Noise the batch at random steps, predict x0, the loss, backward, Adam."""
        b = x0.shape[0]
        t = torch.randint(0, self.steps, (b,), generator=gen)
        eps = torch.randn(x0.shape, generator=gen)
        ab = self.alpha_bar[t][:, None, None]
        x_t = ab.sqrt() * x0 + (1 - ab).sqrt() * eps
        out = self.model(x_t, t, condition, trajectory)
        loss = self.loss(out, x0, t, self.steps)
        optimizer.zero_grad(set_to_none=True)
        loss.backward()
        optimizer.step()
        return loss.item()

    def sample_step(self, batch, trajectory, condition, gen):
        """One DDIM (eta = 0) step from fresh noise at the last step, as our 1-step sampler."""
        t_index = self.steps - 1
        x = torch.randn(batch, self.channels, FRAMES, generator=gen)
        t = torch.full((batch,), t_index, dtype=torch.long)
        now = self.alpha_bar[t_index]
        x0 = self.model(x, t, condition, trajectory)
        eps = (x - now.sqrt() * x0) / (1 - now).sqrt()
        prev = 1.0
        x = x0 * math.sqrt(prev) + eps * math.sqrt(max(0.0, 1 - prev))
        return float(x[0, 0, 0])


def timed(fn, warmup, repeats, min_seconds):
    for _ in range(warmup):
        fn()
    times = []
    start = time.perf_counter()
    while len(times) < repeats or time.perf_counter() - start < min_seconds:
        t0 = time.perf_counter()
        fn()
        times.append((time.perf_counter() - t0) * 1e3)
        if len(times) >= 10 * repeats:
            break
    return times


def emit(record):
    print(json.dumps(record), flush=True)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--threads", type=int, default=None, help="torch.set_num_threads (default: torch's)")
    parser.add_argument("--repeats", type=int, default=10, help="timed runs per step (at least)")
    parser.add_argument("--min-seconds", type=float, default=2.0, help="time each step at least this long")
    parser.add_argument("--only", default="", help="comma-separated substrings of step names to run")
    parser.add_argument("--padding", choices=["edge", "edge-cat", "zeros"], default="edge",
                        help="frame padding (ours: edge); see conv3")
    args = parser.parse_args()
    if args.threads:
        torch.set_num_threads(args.threads)
        torch.set_num_interop_threads(1)
    torch.manual_seed(0)
    gen = torch.Generator().manual_seed(0)
    emit({
        "kind": "info",
        "torch": torch.__version__,
        "threads": torch.get_num_threads(),
        "mkldnn": torch.backends.mkldnn.is_available(),
        "cpu_capability": torch.backends.cpu.get_cpu_capability(),
        "padding": args.padding,
    })
    cases = [
        Case("traj_diff", TrajDiff(64, args.padding), TRAJ_CHANNELS, 300, traj_loss),
        Case("hand_diff", HandDiff(128, args.padding), HAND_CHANNELS, 150, hand_loss),
    ]
    wanted = [w for w in args.only.split(",") if w]

    def selected(name):
        return not wanted or any(w in name for w in wanted)

    for case in cases:
        params = sum(p.numel() for p in case.model.parameters())
        emit({"kind": "params", "name": case.name, "params": params})
        name = f"{case.name}/train_step_b{TRAIN_BATCH}"
        if selected(name):
            case.model.train()
            optimizer = torch.optim.Adam(case.model.parameters(), lr=1e-4, eps=1e-5)
            x0, trajectory, condition = case.inputs(TRAIN_BATCH, gen)
            # oneDNN builds its primitives and the allocator settles over the first few steps.
            times = timed(lambda: case.train_step(optimizer, x0, trajectory, condition, gen), 4,
                          args.repeats, args.min_seconds)
            emit({"kind": "time", "name": name, "median_ms": statistics.median(times),
                  "min_ms": min(times), "runs": len(times)})
        case.model.eval()
        for batch in (1, 16):
            name = f"{case.name}/sample_step_b{batch}"
            if not selected(name):
                continue
            _, trajectory, condition = case.inputs(batch, gen)
            with torch.inference_mode():
                times = timed(lambda: case.sample_step(batch, trajectory, condition, gen), 3,
                              args.repeats, args.min_seconds)
            emit({"kind": "time", "name": name, "median_ms": statistics.median(times),
                  "min_ms": min(times), "runs": len(times)})


if __name__ == "__main__":
    main()
