#!/usr/bin/python3
"""PyTorch peer of the behaviour-cloning policy network (learning/policy_model.h, docs/network.md "Policy
network (behaviour-cloned skills)"), for bench/bench_policy.cpp.

    /usr/bin/python3 bench/torch_policy_bench.py [--reps 20] [--warmup 3] [--steps 10] [--points 1024]
        [--sub-batch 2] [--allocator tuned|glibc] [--no-check]

Plain PyTorch, float32, one thread, as efficient as eager PyTorch reasonably gets: farthest point sampling
in NumPy and the ball query from one distance matmul (both from bench/torch_graph_bench.py), the set
abstractions and the global layer batched over --sub-batch steps at a time (every step has the same point
count, so the steps stack; 2 keeps the largest tensor, (2, 512, 32, 128) float32, under the 32 MiB mmap
threshold of the tuned allocator), torch.nn.LSTMCell over the steps, the heads and the loss batched over the
steps, torch.optim.Adam (lr 1e-4). The heads have PolicyConfig's units: t = translation_unit *
head_translation(h), x = rotation_unit * head_rotation(h) + the identity offset. Memory: as
torch_graph_bench.py, unless --allocator glibc the script re-executes itself with glibc malloc settings that
keep freed memory for reuse (see there).

Measured (one JSON line on stdout; per call, median and p90 over --reps after warm-up):
  train    forward + backward of one sequence of T steps (sampling included) and one Adam step;
  forward  the sequence forward alone, under no_grad;
  act      one deployment step: one cloud -> action with the LSTM state carried, under no_grad, cycling
           through the sequence's clouds.
The sequence is bench_policy.cpp's (synthetic_sequence below).

Before timing, unless --no-check, the float64 version of this model is run with the config (head units
included), inputs and parameters of tests/learning/data/torch_policy_reference.json
(make_torch_policy_reference.py's straightforward model) and its outputs, loss and every parameter gradient
must match the fixture to 1e-9.
"""

import argparse
import json
import math
import os
import sys

import numpy as np
import torch
import torch.nn.functional as F

sys.dont_write_bytecode = True
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import torch_graph_bench as tgb  # noqa: E402  (sampling, timing, allocator settings)

PAPER = {"pos_scale": 10.0, "m1": 512, "r1": 0.02, "k1": 32, "sa1": [64, 64, 128], "m2": 128, "r2": 0.05,
         "k2": 32, "sa2": [128, 128, 256], "global": [768, 1024, 512], "hidden": 128,
         "translation_unit": 0.01, "rotation_unit": 0.1}  # PolicyConfig's defaults
LOSS = {"alpha": 1.0, "beta": 1e-3, "pos_weight": 10.0}
GRIPPER_POINTS = [[0, 0, 0], [0.04, 0, 0.05], [-0.04, 0, 0.05], [0.04, 0, 0.1], [-0.04, 0, 0.1]]
IDENTITY_6D = (1.0, 0.0, 0.0, 0.0, 1.0, 0.0)


class Policy:
    """The parameters by docs/network.md name (registration order of PolicyNetwork), Glorot / zeros."""

    def __init__(self, cfg, dtype=torch.float32, seed=0):
        self.cfg, self.dtype = cfg, dtype
        gen = torch.Generator().manual_seed(seed)
        self.params = {}

        def linear(prefix, c_in, c_out):
            a = math.sqrt(6.0 / (c_in + c_out))
            w = torch.rand(c_out, c_in, generator=gen, dtype=dtype)
            self.params[f"{prefix}.weight"] = (w * 2 - 1) * a
            self.params[f"{prefix}.bias"] = torch.zeros(c_out, dtype=dtype)

        def mlp(prefix, dims):
            for i in range(len(dims) - 1):
                linear(f"{prefix}.{i}", dims[i], dims[i + 1])

        self.sa1_dims = [3] + cfg["sa1"]
        self.sa2_dims = [3 + cfg["sa1"][-1]] + cfg["sa2"]
        self.global_dims = [3 + cfg["sa2"][-1]] + cfg["global"]
        mlp("sa1.mlp", self.sa1_dims)
        mlp("sa2.mlp", self.sa2_dims)
        mlp("global", self.global_dims)
        f, h = cfg["global"][-1], cfg["hidden"]
        for name, shape in (("weight_ih", (4 * h, f)), ("weight_hh", (4 * h, h))):
            a = math.sqrt(6.0 / sum(shape))
            self.params[f"lstm.{name}"] = (torch.rand(*shape, generator=gen, dtype=dtype) * 2 - 1) * a
        self.params["lstm.bias_ih"] = torch.zeros(4 * h, dtype=dtype)
        self.params["lstm.bias_hh"] = torch.zeros(4 * h, dtype=dtype)
        for name, n in (("head_translation", 3), ("head_rotation", 6), ("head_gripper", 1)):
            linear(name, h, n)
        for p in self.params.values():
            p.requires_grad_(True)
        self.cell = torch.nn.LSTMCell(f, h, dtype=dtype)
        self.offset = torch.tensor(IDENTITY_6D, dtype=dtype)

    def leaves(self):
        return list(self.params.values())

    def num_parameters(self):
        return sum(p.numel() for p in self.params.values())

    def mlp(self, prefix, n_layers, x):
        for i in range(n_layers):
            x = F.linear(x, self.params[f"{prefix}.{i}.weight"], self.params[f"{prefix}.{i}.bias"])
            if i + 1 < n_layers:
                x = torch.relu(x)
        return x

    def lstm(self, x, state):
        p = {k: self.params[f"lstm.{k}"] for k in ("weight_ih", "weight_hh", "bias_ih", "bias_hh")}
        return torch.nn.utils.stateless.functional_call(self.cell, p, (x, state))


def sample(cfg, cloud_np, cloud):
    # indices of both set abstractions for one step (no gradients); positions times pos_scale
    s = cfg["pos_scale"]
    pos_np, pos = cloud_np * s, cloud * s
    m1 = min(cfg["m1"], pos.shape[0])
    idx1 = torch.from_numpy(tgb.farthest_point_sampling(pos_np, m1))
    c1 = pos[idx1]
    nbr1 = tgb.ball_query(pos, c1, cfg["r1"] * s, cfg["k1"])
    m2 = min(cfg["m2"], m1)
    idx2 = torch.from_numpy(tgb.farthest_point_sampling(pos_np[idx1.numpy()], m2))
    nbr2 = tgb.ball_query(c1, c1[idx2], cfg["r2"] * s, cfg["k2"])
    return pos, idx1, nbr1, idx2, nbr2


def encode(model, samples):
    # a stack of B steps with equal point counts -> x (B, F)
    pos = torch.stack([s[0] for s in samples])  # (B, N, 3)
    idx1 = torch.stack([s[1] for s in samples])
    nbr1 = torch.stack([s[2] for s in samples])
    idx2 = torch.stack([s[3] for s in samples])
    nbr2 = torch.stack([s[4] for s in samples])
    b = torch.arange(pos.shape[0])[:, None]
    c1 = pos[b, idx1]  # (B, M1, 3)
    bb = b[:, :, None]
    rel1 = pos[bb, nbr1] - c1[:, :, None, :]  # (B, M1, K1, 3)
    f1 = model.mlp("sa1.mlp", len(model.sa1_dims) - 1, rel1).max(dim=2).values  # (B, M1, C1)
    c2 = c1[b, idx2]  # (B, M2, 3)
    h2 = torch.cat([c1[bb, nbr2] - c2[:, :, None, :], f1[bb, nbr2]], dim=-1)  # (B, M2, K2, 3 + C1)
    f2 = model.mlp("sa2.mlp", len(model.sa2_dims) - 1, h2).max(dim=2).values  # (B, M2, C2)
    g = model.mlp("global", len(model.global_dims) - 1, torch.cat([c2, f2], dim=-1))  # (B, M2, F)
    return g.max(dim=1).values


def rotation_6d(x):
    # x (T, 6) -> R (T, 3, 3) with columns [b1 b2 b3]
    a1, a2 = x[:, :3], x[:, 3:]
    b1 = a1 / a1.norm(dim=1, keepdim=True)
    u = a2 - (b1 * a2).sum(1, keepdim=True) * b1
    b2 = u / u.norm(dim=1, keepdim=True)
    return torch.stack([b1, b2, torch.cross(b1, b2, dim=1)], dim=2)


def forward(model, samples, sub_batch, state=None):
    # the per-step features (sub-batched), the LSTM over the steps, the heads: (t, x6, R, z) per step
    x = torch.cat([encode(model, samples[i:i + sub_batch]) for i in range(0, len(samples), sub_batch)])
    h_dim = model.cfg["hidden"]
    h, c = state if state is not None else (torch.zeros(1, h_dim, dtype=model.dtype),
                                            torch.zeros(1, h_dim, dtype=model.dtype))
    hs, cs = [], []
    for t in range(x.shape[0]):
        h, c = model.lstm(x[t:t + 1], (h, c))
        hs.append(h)
        cs.append(c)
    hseq = torch.cat(hs)
    p = model.params
    # the heads in their units (docs/network.md "Output units")
    t_unit, r_unit = model.cfg["translation_unit"], model.cfg["rotation_unit"]
    t = t_unit * F.linear(hseq, p["head_translation.weight"], p["head_translation.bias"])
    x6 = r_unit * F.linear(hseq, p["head_rotation.weight"], p["head_rotation.bias"]) + model.offset
    z = F.linear(hseq, p["head_gripper.weight"], p["head_gripper.bias"])[:, 0]
    return {"features": x, "h": hseq, "c": torch.cat(cs), "translation": t, "rot6d": x6,
            "rotation": rotation_6d(x6), "logit": z, "state": (h, c)}


def bc_loss(out, targets, gripper_points, loss):
    # sum over the steps of alpha Loss_pose + beta BCE (and the two sums)
    t_star, r_star, y = targets
    pred = gripper_points @ out["rotation"].transpose(1, 2) + out["translation"][:, None, :]  # (T, G, 3)
    expert = gripper_points @ r_star.transpose(1, 2) + t_star[:, None, :]
    pose = (pred - expert).abs().sum(dim=2).mean(dim=1).sum()
    bce = F.binary_cross_entropy_with_logits(out["logit"], y, pos_weight=torch.tensor(loss["pos_weight"],
                                             dtype=y.dtype), reduction="sum")
    return loss["alpha"] * pose + loss["beta"] * bce, pose, bce


def synthetic_sequence(steps, points):
    golden = math.pi * (3.0 - math.sqrt(5.0))
    clouds, t_star, r_star, labels = [], [], [], []
    i = np.arange(points, dtype=np.float64)
    z = 1.0 - (2.0 * i + 1.0) / points
    rho = np.sqrt(np.maximum(0.0, 1.0 - z * z))
    phi = i * golden
    for t in range(steps):
        centre = np.array([0.01 * math.sin(0.3 * t), 0.005 * t, 0.2 - 0.01 * t])
        clouds.append(centre + 0.04 * np.stack([rho * np.cos(phi), rho * np.sin(phi), z], axis=1))
        a = 0.02 * t
        r_star.append([[math.cos(a), -math.sin(a), 0], [math.sin(a), math.cos(a), 0], [0, 0, 1]])
        t_star.append([0.0, 0.0, 0.01])
        labels.append(1.0 if t >= steps - 2 else 0.0)
    return clouds, (np.asarray(t_star), np.asarray(r_star), np.asarray(labels))


def check_against_reference(repo):
    # the float64 model on the fixture of make_torch_policy_reference.py: outputs, loss, gradients to 1e-9
    path = os.path.join(repo, "tests", "learning", "data", "torch_policy_reference.json")
    with open(path) as f:
        block = json.load(f)["blocks"]["policy"]
    cfg, tensors = block["config"], block["tensors"]

    def get(key):
        t = tensors[key]
        return torch.tensor(t["data"], dtype=torch.float64).reshape(t["shape"])

    model = Policy(cfg, dtype=torch.float64)
    for name in model.params:
        model.params[name] = get(f"param:{name}").requires_grad_(True)
    steps = cfg["steps"]
    clouds = [get(f"input:cloud_{t}") for t in range(steps)]
    samples = [sample(cfg, c.numpy(), c) for c in clouds]
    targets = (torch.stack([get(f"input:target_translation_{t}") for t in range(steps)]),
               torch.stack([get(f"input:target_rotation_{t}") for t in range(steps)]),
               get("input:target_gripper"))
    out = forward(model, samples, 1)  # the fixture's clouds differ in size: one step at a time
    loss, pose, bce = bc_loss(out, targets, get("input:gripper_points"), cfg)
    loss.backward()
    worst = 0.0
    got = {"features": out["features"], "h": out["h"], "c": out["c"], "translation": out["translation"],
           "rot6d": out["rot6d"], "rotation": out["rotation"].reshape(steps, 9), "logit": out["logit"],
           "loss": loss.reshape(1), "pose_sum": pose.reshape(1), "bce_sum": bce.reshape(1)}
    got.update({f"grad:{n}": p.grad for n, p in model.params.items()})
    for key, value in got.items():
        ref_key = key if key.startswith("grad:") else f"output:{key}"
        r = get(ref_key)
        err = float((value.detach().reshape(r.shape) - r).abs().max()) / max(1.0, float(r.abs().max()))
        worst = max(worst, err)
    if not worst < 1e-9:
        raise RuntimeError(f"check against the reference failed: max relative difference {worst:.3g}")
    return {"fixture_max_rel_diff": worst}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--reps", type=int, default=20)
    ap.add_argument("--warmup", type=int, default=3)
    ap.add_argument("--steps", type=int, default=10)
    ap.add_argument("--points", type=int, default=1024)
    ap.add_argument("--sub-batch", type=int, default=2, help="steps per batched set abstraction")
    ap.add_argument("--no-check", action="store_true", help="skip the float64 check against the fixture")
    ap.add_argument("--allocator", choices=["tuned", "glibc"], default="tuned")
    args = ap.parse_args()
    if args.allocator == "tuned" and any(os.environ.get(k) != v for k, v in tgb.ALLOCATOR_ENV.items()):
        env = dict(os.environ, **tgb.ALLOCATOR_ENV)
        os.execve(sys.executable, [sys.executable, os.path.abspath(__file__), *sys.argv[1:]], env)
    for flag in ("reps", "warmup", "steps", "points", "sub_batch"):
        if getattr(args, flag) < 1:
            raise SystemExit(f"--{flag.replace('_', '-')} must be >= 1, got {getattr(args, flag)}")
    torch.set_num_threads(1)
    torch.set_num_interop_threads(1)
    torch.manual_seed(0)
    check = None
    if not args.no_check:
        check = check_against_reference(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

    model = Policy(PAPER)
    clouds_np, targets_np = synthetic_sequence(args.steps, args.points)
    clouds_np = [np.ascontiguousarray(c, dtype=np.float32) for c in clouds_np]
    clouds = [torch.from_numpy(c) for c in clouds_np]
    targets = tuple(torch.tensor(a, dtype=torch.float32) for a in targets_np)
    gripper_points = torch.tensor(GRIPPER_POINTS, dtype=torch.float32)

    # act: one cloud -> action, state carried
    act_t = tgb.Timer()
    checksum = 0.0
    state = None
    with torch.no_grad():
        for i in range(args.warmup + max(args.reps, 5 * args.steps)):
            t = i % args.steps
            if t == 0:
                state = None
            with act_t:
                out = forward(model, [sample(PAPER, clouds_np[t], clouds[t])], 1, state)
                state = out["state"]
                action = (out["translation"][0], out["rotation"][0], out["logit"][0])
            if i >= args.warmup:
                act_t.keep()
            if i < args.steps:
                checksum += float(action[0].sum()) + float(action[2])

    forward_t = tgb.Timer()
    with torch.no_grad():
        for i in range(args.warmup + max(5, args.reps // 2)):
            with forward_t:
                forward(model, [sample(PAPER, cn, c) for cn, c in zip(clouds_np, clouds)], args.sub_batch)
            if i >= args.warmup:
                forward_t.keep()

    opt = torch.optim.Adam(model.leaves(), lr=1e-4)
    train_t = tgb.Timer()
    first_loss = loss_value = None
    for i in range(args.warmup + args.reps):
        with train_t:
            opt.zero_grad(set_to_none=True)
            samples = [sample(PAPER, cn, c) for cn, c in zip(clouds_np, clouds)]
            out = forward(model, samples, args.sub_batch)
            loss, _, _ = bc_loss(out, targets, gripper_points, LOSS)
            (loss / args.steps).backward()
            opt.step()
        if i >= args.warmup:
            train_t.keep()
        loss_value = float(loss) / args.steps
        if first_loss is None:
            first_loss = loss_value
        if not math.isfinite(loss_value):
            raise RuntimeError(f"training loss is not finite at step {i}")

    print(json.dumps({
        "bench": "torch_policy", "torch_version": torch.__version__, "threads": torch.get_num_threads(),
        "dtype": "float32", "parameters": model.num_parameters(), "config": PAPER,
        "sequence": {"steps": args.steps, "points": args.points}, "sub_batch": args.sub_batch,
        "train_ms": tgb.stats(train_t.wall, train_t.cpu),
        "forward_ms": tgb.stats(forward_t.wall, forward_t.cpu),
        "act_ms": tgb.stats(act_t.wall, act_t.cpu), "first_loss": first_loss, "final_loss": loss_value,
        "act_checksum": checksum, "allocator": args.allocator, "blas": tgb.blas_info(), "check": check,
    }))
    return 0


if __name__ == "__main__":
    sys.exit(main())
