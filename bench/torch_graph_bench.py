#!/usr/bin/python3
"""PyTorch peer of the `graph` affordance model (docs/network.md), for bench/bench_learning.cpp.

    /usr/bin/python3 bench/torch_graph_bench.py [--threads 1] [--preset paper] [--reps 50] [--warmup 5]
        [--scene FILE] [--sub-batch 4] [--allocator tuned|glibc] [--no-check]

Plain PyTorch (no PyG), float32, as efficient as eager PyTorch reasonably gets: dense batched tensors per
relation (every relation is fully connected, so a relation is a (B, D, S, G) broadcast, never a loop over
edges), the three lin_l of a source type and the three lin_r of a destination type fused into one matmul,
the edge term W_e (p_j - p_i) split into per-node terms (z_ij = (xR_i - W_e p_i) + (xL_j + W_e p_j)),
farthest point sampling in NumPy (a Python loop over torch ops is ~8x slower), ball query from one
distance matmul plus nonzero (first K in index order without sorting).

Memory: on this machine (a VM) the first touch of fresh memory costs ~25 us per 4 KiB page, and glibc's
posix_memalign path (torch's CPU allocator) does not reuse a just-freed chunk of the same size, so by default
every large tensor is fresh memory and eager PyTorch spends most of its time in page faults. Unless
--allocator glibc, the script re-executes itself with MALLOC_MMAP_THRESHOLD_=32 MiB,
MALLOC_TRIM_THRESHOLD_=16 GiB and MALLOC_TOP_PAD_=1 GiB, so that freed memory stays in the heap and is
reused (about 2.5x less CPU time per training step here), and with OMP_WAIT_POLICY=PASSIVE; the training batch is also run in sub-batches (--sub-batch, default 4
configurations) so that the largest tensor, (B, 64, 64, 256) float32, stays under the 32 MiB mmap limit.
The BLAS is whatever Debian's torch is linked to (ATLAS on this machine; reported in the output).

Measured (one JSON line on stdout; timings are per call, median and p90 over --reps after warm-up):
  deploy   scene encoding cached (set abstraction, gat1's target/obstacle relations and every
           robot-independent term, computed once outside the timed loop); per call: forward from the
           key point positions K (R, 3) to the logit, and backward to d logit / d K; batch 1.
  train    forward + backward of the whole model (sampling and set abstraction included) and one Adam step
           for a batch of 32 samples: 4 scenes x 8 configurations, each scene's encoding shared by its 8.
  train_sampling  the FPS + ball query part of one training step (index computations, no gradients).
  encode   one scene encoding (deployment), for reference.

Scene (closed form, no random numbers, so that bench_learning.cpp builds exactly the same clouds; the
formulas are in synthetic_scene and synthetic_keypoints below), for scene s = 0..3:
  target    600 points on a Fibonacci sphere, radius 0.04 m, centre (0.55 + 0.05 s, -0.1 + 0.05 s, 0.05);
  obstacle  6000 points: 4000 on the table z = 0, x in [0.2, 1.0], y in [-0.4, 0.4] (R2 low-discrepancy
            sequence), and two Fibonacci spheres of 1000 points, radius 0.06, centres
            (0.45, 0.2 - 0.03 s, 0.06) and (0.75, -0.25 + 0.03 s, 0.06);
  keypoints configuration c: K_k = (0.08 k + 0.01 c, 0.1 sin(0.5 k + 0.7 c + 0.3 s),
            0.35 + 0.05 cos(0.9 k + 0.4 c) - 0.03 k), k = 0..7; label = ((8 s + c) mod 3 == 0).
  Deployment uses scene 0 and cycles through configurations c = 0..15.
--scene FILE replaces the clouds: {"target": [[x, y, z], ...], "obstacle": [...]} or {"scenes": [those]}
(cycled to 4 scenes).

Before timing, unless --no-check, the float64 version of this model is checked on a small scene against
the straightforward reference blocks of tests/learning/make_torch_reference.py (the fixture generator):
cached deployment logit and d logit / d K for 3 configurations, and, through the training path, the
gradients of three parameters (an SA weight, a gat1 att, a gat2 lin_edge); it fails above 1e-9.
"""

import argparse
import json
import math
import os
import sys
import time

import numpy as np
import torch
import torch.nn.functional as F

NODE_TYPES = ("target", "obstacle", "robot")
RELATIONS = [(s, d) for s in NODE_TYPES for d in NODE_TYPES]  # src-major, docs/network.md
STATIC = ("target", "obstacle")  # node types that do not depend on the robot
NEGATIVE_SLOPE = 0.2

PRESETS = {
    "paper": dict(ratio1=0.25, max1=512, r1=0.04, K1=32, ratio2=0.125, max2=64, r2=0.12, K2=32, a=64, b=128,
                  C=256, G=256),
    "small": dict(ratio1=0.25, max1=256, r1=0.04, K1=16, ratio2=0.125, max2=32, r2=0.12, K2=16, a=32, b=64,
                  C=128, G=128),
}


def round_half_up(x):
    return int(math.floor(x + 0.5))  # C++ std::round for x >= 0 (Python's round() is banker's rounding)


def num_centroids(ratio, n, cap):
    return max(1, min(round_half_up(ratio * n), cap))


# ---------------------------------------------------------------------------------------------------------
# Scenes


def fibonacci_sphere(n, centre, radius):
    i = np.arange(n, dtype=np.float64)
    z = 1.0 - (2.0 * i + 1.0) / n
    rho = np.sqrt(np.maximum(0.0, 1.0 - z * z))
    phi = i * (math.pi * (3.0 - math.sqrt(5.0)))
    return np.asarray(centre) + radius * np.stack([rho * np.cos(phi), rho * np.sin(phi), z], axis=1)


def r2_table(n, x0, x1, y0, y1, z):
    g = 1.32471795724474602596  # plastic number: R2 sequence u_i = frac(0.5 + i / g), v_i = frac(0.5 + i / g^2)
    i = np.arange(n, dtype=np.float64)
    u = np.mod(0.5 + i / g, 1.0)
    v = np.mod(0.5 + i / (g * g), 1.0)
    return np.stack([x0 + (x1 - x0) * u, y0 + (y1 - y0) * v, np.full(n, z)], axis=1)


def synthetic_scene(s):
    target = fibonacci_sphere(600, (0.55 + 0.05 * s, -0.1 + 0.05 * s, 0.05), 0.04)
    obstacle = np.concatenate([
        r2_table(4000, 0.2, 1.0, -0.4, 0.4, 0.0),
        fibonacci_sphere(1000, (0.45, 0.2 - 0.03 * s, 0.06), 0.06),
        fibonacci_sphere(1000, (0.75, -0.25 + 0.03 * s, 0.06), 0.06),
    ])
    return target, obstacle


def synthetic_keypoints(s, c, r=8):
    k = np.arange(r, dtype=np.float64)
    return np.stack([0.08 * k + 0.01 * c, 0.1 * np.sin(0.5 * k + 0.7 * c + 0.3 * s),
                     0.35 + 0.05 * np.cos(0.9 * k + 0.4 * c) - 0.03 * k], axis=1)


def load_scenes(path):
    with open(path) as f:
        j = json.load(f)
    scenes = j["scenes"] if "scenes" in j else [j]
    out = []
    for i, sc in enumerate(scenes):
        clouds = []
        for key in ("target", "obstacle"):
            if key not in sc:
                raise RuntimeError(f"{path}: scene {i} has no field '{key}'")
            a = np.asarray(sc[key], dtype=np.float64).reshape(-1, 3) if len(sc[key]) else np.zeros((0, 3))
            clouds.append(a)
        if len(clouds[0]) == 0:
            raise RuntimeError(f"{path}: scene {i} has an empty 'target' cloud")
        out.append(tuple(clouds))
    return out


# ---------------------------------------------------------------------------------------------------------
# Sampling (index computations; no gradients)


def farthest_point_sampling(pos, m):
    # pos (N, 3) numpy -> (m) int64 indices; start at 0, squared distances, ties to the lowest index.
    x, y, z = (np.ascontiguousarray(pos[:, a]) for a in range(3))
    dist = np.full(len(x), np.inf, dtype=pos.dtype)
    idx = np.zeros(m, dtype=np.int64)
    last = 0
    for k in range(1, m):
        d = (x - x[last]) ** 2 + (y - y[last]) ** 2 + (z - z[last]) ** 2
        np.minimum(dist, d, out=dist)
        last = int(dist.argmax())
        idx[k] = last
    return idx


def ball_query(pos, centroids, r, k):
    # pos (N, 3), centroids (M, 3) torch -> (M, k) int64: the first k points in index order with
    # |p - c| < r, padded with the first found (the centroid itself is always found).
    d2 = (centroids * centroids).sum(1, keepdim=True) - 2 * centroids @ pos.T + (pos * pos).sum(1)  # (M, N)
    inside = d2 < r * r
    idx = torch.arange(centroids.shape[0])
    inside[idx, torch.argmin(d2, dim=1)] = True  # the centroid itself, whatever the rounding of d2
    rows, cols = inside.nonzero(as_tuple=True)  # row-major: index order within a row
    count = inside.sum(1)  # (M)
    start = torch.cumsum(count, 0) - count
    rank = torch.arange(rows.shape[0]) - start[rows]
    keep = rank < k
    out = torch.full((centroids.shape[0], k), -1, dtype=torch.long)
    out[rows[keep], rank[keep]] = cols[keep]
    return torch.where(out >= 0, out, out[:, :1])


def sample_cloud(pos_np, pos, cfg):
    # Both SA layers' indices for one cloud: (idx1 (M1), nbr1 (M1, K1), idx2 (M2), nbr2 (M2, K2)).
    m1 = num_centroids(cfg["ratio1"], pos.shape[0], cfg["max1"])
    idx1 = farthest_point_sampling(pos_np, m1)
    c1 = pos[idx1]
    nbr1 = ball_query(pos, c1, cfg["r1"], cfg["K1"])
    m2 = num_centroids(cfg["ratio2"], m1, cfg["max2"])
    idx2 = farthest_point_sampling(pos_np[idx1], m2)
    nbr2 = ball_query(c1, c1[idx2], cfg["r2"], cfg["K2"])
    return torch.from_numpy(idx1), nbr1, torch.from_numpy(idx2), nbr2


# ---------------------------------------------------------------------------------------------------------
# The model


class GraphModel:
    """Parameters of the `graph` model. Every docs/network.md name is a view into one of a few leaves (the
    tensors Adam updates): SA, pooling and head parameters are leaves of their own; per GAT layer, lin_l of
    the 3 relations out of a source type is one fused leaf (3G, c_src) (slots in destination order), lin_r of
    the 3 relations into a destination type one (3G, c_dst) (slots in source order), and all lin_edge (9G, 3),
    att (9, G) and bias (9, G) of the layer one each (relation order)."""

    def __init__(self, cfg, num_keypoints, seed=0, dtype=torch.float32):
        self.cfg, self.R, self.dtype = cfg, num_keypoints, dtype
        gen = torch.Generator().manual_seed(seed)
        a, b, c, g = cfg["a"], cfg["b"], cfg["C"], cfg["G"]
        self.leaves = []
        self.where = {}  # name -> (leaf index, index into the leaf), in docs/network.md order

        def glorot(rows, cols):
            lim = math.sqrt(6.0 / (rows + cols))
            return ((torch.rand(rows, cols, generator=gen, dtype=torch.float64) * 2 - 1) * lim).to(dtype)

        def leaf(t):
            self.leaves.append(t)
            return len(self.leaves) - 1

        def single(name, t):
            self.where[name] = (leaf(t), ...)
            return self.where[name][0]

        self.struct = {"sa": {}, "gat": {}, "pool": {}, "head": None}
        for cloud in STATIC:
            for layer, dims in ((1, [3, a, a, b]), (2, [3 + b, b, b, c])):
                self.struct["sa"][(cloud, layer)] = [
                    (single(f"sa_{cloud}.{layer}.mlp.{i}.weight", glorot(dims[i + 1], dims[i])),
                     single(f"sa_{cloud}.{layer}.mlp.{i}.bias", torch.zeros(dims[i + 1], dtype=dtype)))
                    for i in range(len(dims) - 1)]
        for layer, in_dims in (("gat1", {"target": c, "obstacle": c, "robot": num_keypoints}),
                               ("gat2", {t: g for t in NODE_TYPES})):
            p = {
                "wl": {s: torch.zeros(3 * g, in_dims[s], dtype=dtype) for s in NODE_TYPES},
                "bl": {s: torch.zeros(3 * g, dtype=dtype) for s in NODE_TYPES},
                "wr": {d: torch.zeros(3 * g, in_dims[d], dtype=dtype) for d in NODE_TYPES},
                "br": {d: torch.zeros(3 * g, dtype=dtype) for d in NODE_TYPES},
                "we": torch.zeros(9 * g, 3, dtype=dtype),
                "att": torch.zeros(9, g, dtype=dtype),
                "bias": torch.zeros(9, g, dtype=dtype),
            }
            ids = {key: ({t: leaf(v) for t, v in val.items()} if isinstance(val, dict) else leaf(val))
                   for key, val in p.items()}
            for r, (s, d) in enumerate(RELATIONS):  # glorot per relation, in the docs' parameter order
                si, di = NODE_TYPES.index(s), NODE_TYPES.index(d)
                ls, ld, lr = slice(di * g, (di + 1) * g), slice(si * g, (si + 1) * g), slice(r * g, (r + 1) * g)
                pre = f"{layer}.{s}__{d}"
                p["wl"][s][ls] = glorot(g, in_dims[s])
                self.where[f"{pre}.lin_l.weight"] = (ids["wl"][s], ls)
                self.where[f"{pre}.lin_l.bias"] = (ids["bl"][s], ls)
                p["wr"][d][ld] = glorot(g, in_dims[d])
                self.where[f"{pre}.lin_r.weight"] = (ids["wr"][d], ld)
                self.where[f"{pre}.lin_r.bias"] = (ids["br"][d], ld)
                p["we"][lr] = glorot(g, 3)
                self.where[f"{pre}.lin_edge.weight"] = (ids["we"], lr)
                p["att"][r] = glorot(1, g)[0]
                self.where[f"{pre}.att"] = (ids["att"], r)
                self.where[f"{pre}.bias"] = (ids["bias"], r)
            self.struct["gat"][layer] = ids
        for t in NODE_TYPES:
            self.struct["pool"][t] = (single(f"pool.{t}.gate.weight", glorot(1, g)),
                                      single(f"pool.{t}.gate.bias", torch.zeros(1, dtype=dtype)),
                                      single(f"pool.{t}.theta.weight", glorot(g, g)),
                                      single(f"pool.{t}.theta.bias", torch.zeros(g, dtype=dtype)))
        self.struct["head"] = (single("head.weight", glorot(1, g)), single("head.bias", torch.zeros(1, dtype=dtype)))
        self.requires_grad_(True)

    def _bind(self):
        L = self.leaves
        self.sa = {k: [(L[w], L[b]) for w, b in v] for k, v in self.struct["sa"].items()}
        self.gat = {layer: {key: ({t: L[i] for t, i in val.items()} if isinstance(val, dict) else L[val])
                            for key, val in ids.items()} for layer, ids in self.struct["gat"].items()}
        self.pool = {t: tuple(L[i] for i in v) for t, v in self.struct["pool"].items()}
        self.head = tuple(L[i] for i in self.struct["head"])
        self.named = {name: L[i][idx] for name, (i, idx) in self.where.items()}  # views

    def grad_of(self, name):
        i, idx = self.where[name]
        g = self.leaves[i].grad
        return None if g is None else g[idx]

    def num_parameters(self):
        return sum(t.numel() for t in self.leaves)

    def to(self, dtype):
        """A copy with the same parameter values in another dtype."""
        other = GraphModel.__new__(GraphModel)
        other.cfg, other.R, other.dtype = self.cfg, self.R, dtype
        other.struct, other.where = self.struct, self.where
        other.leaves = [t.detach().to(dtype) for t in self.leaves]
        return other.requires_grad_(True)

    def requires_grad_(self, flag):
        for t in self.leaves:
            t.requires_grad_(flag)
        self._bind()  # views taken again, so that they carry (or drop) the autograd history
        return self


def mlp(ws, x):
    # Linear, ReLU, ..., Linear (plain last layer); x (..., c0) -> (..., ck)
    for i, (w, b) in enumerate(ws):
        x = F.linear(x, w, b)
        if i + 1 < len(ws):
            x = torch.relu(x)
    return x


def set_abstraction(ws, pos, feat, idx, nbr):
    # pos (N, 3), feat (N, C_in) or None, idx (M), nbr (M, K) -> centroids (M, 3), features (M, C_out)
    cpos = pos[idx]  # (M, 3)
    rel = pos[nbr] - cpos[:, None, :]  # (M, K, 3)
    h = rel if feat is None else torch.cat([rel, feat[nbr]], dim=-1)  # (M, K, 3 + C_in)
    return cpos, mlp(ws, h).amax(dim=1)  # (M, C_out); padded duplicates tie, amax splits their gradient


def encode_clouds(model, clouds, samples):
    # -> node positions pos[t] (n_t, 3) and features x[t] (n_t, C) for t in target, obstacle
    pos, x = {}, {}
    for cloud, p in zip(STATIC, clouds):
        if p.shape[0] == 0:
            pos[cloud] = p.new_zeros(0, 3)
            x[cloud] = p.new_zeros(0, model.cfg["C"])
            continue
        idx1, nbr1, idx2, nbr2 = samples[cloud]
        c1, f1 = set_abstraction(model.sa[(cloud, 1)], p, None, idx1, nbr1)
        pos[cloud], x[cloud] = set_abstraction(model.sa[(cloud, 2)], c1, f1, idx2, nbr2)
    return pos, x


def relation(p, r, xl, xr, pe_src, pe_dst):
    # One fully connected GATv2 relation, batched. xl (B|1, S, G), xr (B|1, D, G), pe_* = W_e p (., ., G)
    # -> out (B, D, G) without the bias.
    # z_ij = xR_i + xL_j + W_e (p_j - p_i) = (xR_i - W_e p_i) + (xL_j + W_e p_j)
    z = (xr - pe_dst)[:, :, None, :] + (xl + pe_src)[:, None, :, :]  # (B, D, S, G)
    s = F.leaky_relu(z, NEGATIVE_SLOPE) @ p["att"][r]  # (B, D, S)
    # softmax over the sources; torch's max-subtracted softmax: its denominator is >= 1, so PyG's + 1e-16
    # does not change a float32 (or float64) result
    return torch.softmax(s, dim=-1) @ xl  # (B, D, G)


def gat_terms(model, layer, x, pos, types):
    # Per node type t in types: xL (B|1, n_t, 3G) for the relations out of t (slots = dst order), xR for the
    # relations into t (slots = src order), and W_e p for all 9 relations (B|1, n_t, 9G).
    p = model.gat[layer]
    xl = {t: F.linear(x[t], p["wl"][t], p["bl"][t]) for t in types}
    xr = {t: F.linear(x[t], p["wr"][t], p["br"][t]) for t in types}
    pe = {t: pos[t] @ p["we"].T for t in types}
    return xl, xr, pe


def gat_layer(model, layer, terms, out_into, relations, counts):
    # Adds the relations' messages into out_into[d] (B, n_d, G) (None = not yet started) and returns it.
    p, g = model.gat[layer], model.cfg["G"]
    xl, xr, pe = terms
    for s, d in relations:
        if counts[s] == 0 or counts[d] == 0:
            continue
        r = RELATIONS.index((s, d))
        si, di = NODE_TYPES.index(s), NODE_TYPES.index(d)
        y = relation(p, r, xl[s][..., di * g:(di + 1) * g], xr[d][..., si * g:(si + 1) * g],
                     pe[s][..., r * g:(r + 1) * g], pe[d][..., r * g:(r + 1) * g]) + p["bias"][r]
        out_into[d] = y if out_into.get(d) is None else out_into[d] + y
    return out_into


ROBOT_RELATIONS = [rel for rel in RELATIONS if "robot" in rel]
STATIC_RELATIONS = [rel for rel in RELATIONS if "robot" not in rel]


def encode_static(model, pos, x):
    # Everything of gat1 that does not depend on the robot, batch 1: the four target/obstacle relations'
    # sums (1, n_d, G), xL/xR/W_e p of target and obstacle nodes, and xL/xR of the one-hot robot nodes.
    counts = {t: pos[t].shape[0] for t in STATIC}
    counts["robot"] = model.R
    xs = {t: x[t][None] for t in STATIC}
    ps = {t: pos[t][None] for t in STATIC}
    terms = gat_terms(model, "gat1", xs, ps, STATIC)
    partial = gat_layer(model, "gat1", terms, {}, STATIC_RELATIONS, counts)
    p = model.gat["gat1"]
    eye = torch.eye(model.R, dtype=model.dtype)[None]  # (1, R, R) one-hot ids
    terms[0]["robot"] = F.linear(eye, p["wl"]["robot"], p["bl"]["robot"])
    terms[1]["robot"] = F.linear(eye, p["wr"]["robot"], p["br"]["robot"])
    return {"pos": ps, "counts": counts, "terms": terms, "partial": partial,
            "gat2_pe": {t: ps[t] @ model.gat["gat2"]["we"].T for t in STATIC}}


def score_batch(model, enc, keypoints):
    # keypoints (B, R, 3) -> logits (B)
    counts = enc["counts"]
    xl, xr, pe = enc["terms"]
    pe = dict(pe)
    pe["robot"] = keypoints @ model.gat["gat1"]["we"].T  # (B, R, 9G)
    x1 = gat_layer(model, "gat1", (xl, xr, pe), dict(enc["partial"]), ROBOT_RELATIONS, counts)
    x1 = {t: torch.relu(v) for t, v in x1.items()}  # (B, n_t, G)
    p2 = model.gat["gat2"]
    xl2 = {t: F.linear(x1[t], p2["wl"][t], p2["bl"][t]) for t in x1}
    xr2 = {t: F.linear(x1[t], p2["wr"][t], p2["br"][t]) for t in x1}
    pe2 = dict(enc["gat2_pe"])
    pe2["robot"] = keypoints @ p2["we"].T
    x2 = gat_layer(model, "gat2", (xl2, xr2, pe2), {}, RELATIONS, counts)
    r = 0
    for t, v in x2.items():  # attention pooling per node type, summed
        wg, bg, wt, bt = model.pool[t]
        gate = torch.softmax(F.linear(v, wg, bg)[..., 0], dim=-1)  # (B, n_t)
        r = r + (gate[:, None, :] @ F.linear(v, wt, bt))[:, 0, :]  # (B, G)
    return F.linear(r, *model.head)[:, 0]  # (B)


def bce_sum(logits, labels, pos_weight):
    return -(pos_weight * labels * F.logsigmoid(logits) + (1 - labels) * F.logsigmoid(-logits)).sum()


def train_step(model, opt, scenes, keypoints, labels, pos_weight, cfg, sub_batch):
    # scenes: list of (clouds (torch), clouds (numpy)); keypoints[s] (8, R, 3); labels[s] (8)
    opt.zero_grad(set_to_none=True)
    total = sum(k.shape[0] for k in keypoints)
    loss_value = 0.0
    for (clouds, clouds_np), kp, lab in zip(scenes, keypoints, labels):
        samples = {c: sample_cloud(pn, p, cfg) for c, p, pn in zip(STATIC, clouds, clouds_np) if p.shape[0]}
        pos, x = encode_clouds(model, clouds, samples)
        enc = encode_static(model, pos, x)
        logits = torch.cat([score_batch(model, enc, kp[i:i + sub_batch]) for i in range(0, kp.shape[0], sub_batch)])
        loss = bce_sum(logits, lab, pos_weight) / total  # batch mean over all 32 samples
        loss.backward()  # per scene: frees the scene's graph before the next one
        loss_value += float(loss)
    opt.step()
    return loss_value


# ---------------------------------------------------------------------------------------------------------
# Check against the reference blocks of the fixture generator (float64, small scene)


def check_against_reference(model32, cfg, repo):
    sys.path.insert(0, os.path.join(repo, "tests", "learning"))
    import make_torch_reference as ref

    model = model32.to(torch.float64)
    dt = torch.float64
    target = torch.tensor(fibonacci_sphere(120, (0.55, -0.1, 0.05), 0.04), dtype=dt)
    obstacle = torch.tensor(np.concatenate([r2_table(300, 0.3, 0.7, -0.2, 0.2, 0.0),
                                            fibonacci_sphere(100, (0.45, 0.1, 0.06), 0.06)]), dtype=dt)
    clouds = (target, obstacle)
    kps = torch.tensor(np.stack([synthetic_keypoints(0, c, model.R) for c in range(3)]), dtype=dt)

    store = ref.ParameterStore()
    store.tensors = model.named

    def reference_logit(k):
        # straightforward: reference SA (its own FPS / ball query), hetero GATv2, pooling, head
        pos, x = {}, {}
        for cloud, p in zip(STATIC, clouds):
            m1 = num_centroids(cfg["ratio1"], p.shape[0], cfg["max1"])
            m2 = num_centroids(cfg["ratio2"], m1, cfg["max2"])
            d1 = [3, cfg["a"], cfg["a"], cfg["b"]]
            d2 = [3 + cfg["b"], cfg["b"], cfg["b"], cfg["C"]]
            _, c1, _, f1 = ref.set_abstraction(store, f"sa_{cloud}.1", d1, p, None, m1, cfg["r1"], cfg["K1"])
            _, pos[cloud], _, x[cloud] = ref.set_abstraction(store, f"sa_{cloud}.2", d2, c1, f1, m2,
                                                             cfg["r2"], cfg["K2"])
        pos["robot"], x["robot"] = k, torch.eye(model.R, dtype=dt)
        x2 = ref.hetero_net(store, x, pos)
        return ref.linear(store, "head", ref.attention_pooling(store, x2)[None, :])[0, 0]

    # deployment: cached encoding, logit and d logit / d K
    model.requires_grad_(False)
    with torch.no_grad():
        samples = {c: sample_cloud(p.numpy(), p, cfg) for c, p in zip(STATIC, clouds)}
        enc = encode_static(model, *encode_clouds(model, clouds, samples))
    worst = 0.0
    for c in range(kps.shape[0]):
        k = kps[c].clone().requires_grad_(True)
        logit = score_batch(model, enc, k[None])[0]
        (grad,) = torch.autograd.grad(logit, k)
        k_ref = kps[c].clone().requires_grad_(True)
        logit_ref = reference_logit(k_ref)
        (grad_ref,) = torch.autograd.grad(logit_ref, k_ref)
        worst = max(worst, abs(float(logit - logit_ref)), float((grad - grad_ref).abs().max()))
    # training path: logits of a batch and the gradient of a gat2 parameter and an SA parameter
    model.requires_grad_(True)
    samples = {c: sample_cloud(p.numpy(), p, cfg) for c, p in zip(STATIC, clouds)}
    logits = score_batch(model, encode_static(model, *encode_clouds(model, clouds, samples)), kps)
    labels = torch.tensor([1.0, 0.0, 1.0], dtype=dt)
    bce_sum(logits, labels, 2.5).backward()
    names = ["gat2.robot__obstacle.lin_edge.weight", "sa_obstacle.1.mlp.0.weight", "gat1.target__robot.att"]
    got = {n: model.grad_of(n).clone() for n in names}
    for t in model.leaves:
        t.grad = None
    model.requires_grad_(False)
    leaves = [model.named[n].detach().clone().requires_grad_(True) for n in names]
    ref_store = dict(model.named)
    ref_store.update(dict(zip(names, leaves)))
    store.tensors = ref_store
    loss_ref = bce_sum(torch.stack([reference_logit(kps[c]) for c in range(kps.shape[0])]), labels, 2.5)
    grads_ref = torch.autograd.grad(loss_ref, leaves)
    # the fused leaves' gradients, seen through the named views
    worst_grad = 0.0
    for n, gref in zip(names, grads_ref):
        g = got[n]
        worst_grad = max(worst_grad, float((g - gref).abs().max()) / max(1.0, float(gref.abs().max())))
    if not (worst < 1e-9 and worst_grad < 1e-9):
        raise RuntimeError(f"check against the reference failed: deploy max diff {worst:.3g}, "
                           f"parameter gradient max rel diff {worst_grad:.3g}")
    return {"deploy_max_abs_diff": worst, "param_grad_max_rel_diff": worst_grad}


# ---------------------------------------------------------------------------------------------------------


def stats(times_s, cpu_s=None):
    ms = np.asarray(times_s) * 1e3
    out = {"median": round(float(np.median(ms)), 4), "p90": round(float(np.percentile(ms, 90)), 4),
           "reps": len(ms)}
    if cpu_s is not None:  # process CPU time (user + system, all threads) per call
        out["cpu_median"] = round(float(np.median(np.asarray(cpu_s) * 1e3)), 4)
    return out


class Timer:
    def __init__(self):
        self.wall, self.cpu = [], []

    def __enter__(self):
        self.t0, self.c0 = time.perf_counter(), time.process_time()
        return self

    def __exit__(self, *exc):
        self.last = (time.perf_counter() - self.t0, time.process_time() - self.c0)

    def keep(self):
        self.wall.append(self.last[0])
        self.cpu.append(self.last[1])


ALLOCATOR_ENV = {"MALLOC_MMAP_THRESHOLD_": str(32 << 20), "MALLOC_TRIM_THRESHOLD_": str(16 << 30),
                 "MALLOC_TOP_PAD_": str(1 << 30),
                 # OpenMP workers that spin while waiting starve each other on a shared 2-core machine
                 # (--threads 2: 10 s instead of 1.7 s CPU per training step)
                 "OMP_WAIT_POLICY": "PASSIVE"}


def blas_info():
    # the BLAS library actually mapped (Debian's torch is built against the generic libblas.so.3, which
    # the alternatives system points at ATLAS, OpenBLAS, ...)
    torch.ones(2, 2) @ torch.ones(2, 2)
    try:
        with open("/proc/self/maps") as f:
            libs = sorted({line.split()[-1] for line in f if "blas" in line.split()[-1].lower()})
        if libs:
            return ",".join(os.path.realpath(p) for p in libs)
    except OSError:
        pass
    return "unknown"


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--preset", choices=sorted(PRESETS), default="paper")
    ap.add_argument("--reps", type=int, default=50, help="timed repetitions per measurement (>= 50)")
    ap.add_argument("--warmup", type=int, default=5)
    ap.add_argument("--scene", help="JSON clouds instead of the synthetic scenes")
    ap.add_argument("--no-check", action="store_true", help="skip the float64 check against the reference")
    ap.add_argument("--sub-batch", type=int, default=4, help="configurations per forward in training")
    ap.add_argument("--allocator", choices=["tuned", "glibc"], default="tuned",
                    help="tuned: re-execute with glibc malloc settings that keep freed memory (see the top)")
    args = ap.parse_args()
    if args.allocator == "tuned" and any(os.environ.get(k) != v for k, v in ALLOCATOR_ENV.items()):
        env = dict(os.environ, **ALLOCATOR_ENV)
        os.execve(sys.executable, [sys.executable, os.path.abspath(__file__), *sys.argv[1:]], env)
    if args.sub_batch < 1:
        raise SystemExit(f"--sub-batch must be >= 1, got {args.sub_batch}")
    if args.threads < 1:
        raise SystemExit(f"--threads must be >= 1, got {args.threads}")
    torch.set_num_threads(args.threads)
    torch.set_num_interop_threads(1)
    torch.manual_seed(0)
    cfg = PRESETS[args.preset]
    R = 8

    model = GraphModel(cfg, R, seed=0)
    check = None
    if not args.no_check:
        check = check_against_reference(model, cfg, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

    raw = load_scenes(args.scene) if args.scene else [synthetic_scene(s) for s in range(4)]
    raw = [raw[i % len(raw)] for i in range(4)]
    scenes = [(tuple(torch.tensor(c, dtype=torch.float32) for c in sc),
               tuple(np.ascontiguousarray(c, dtype=np.float32) for c in sc)) for sc in raw]
    kp = [torch.tensor(np.stack([synthetic_keypoints(s, c, R) for c in range(8)]), dtype=torch.float32)
          for s in range(4)]
    labels = [torch.tensor([float((8 * s + c) % 3 == 0) for c in range(8)]) for s in range(4)]
    deploy_kp = [torch.tensor(synthetic_keypoints(0, c, R), dtype=torch.float32) for c in range(16)]

    # (a) deployment
    model.requires_grad_(False)
    clouds, clouds_np = scenes[0]

    def encode():
        with torch.no_grad():
            samples = {c: sample_cloud(pn, p, cfg) for c, p, pn in zip(STATIC, clouds, clouds_np) if p.shape[0]}
            return encode_static(model, *encode_clouds(model, clouds, samples))

    enc_t = Timer()
    for i in range(args.warmup + max(5, args.reps // 5)):
        with enc_t:
            enc = encode()
        if i >= args.warmup:
            enc_t.keep()
    deploy_t = Timer()
    checksum = 0.0
    for i in range(args.warmup + args.reps):
        k = deploy_kp[i % len(deploy_kp)].clone().requires_grad_(True)
        with deploy_t:
            logit = score_batch(model, enc, k[None])[0]
            (grad,) = torch.autograd.grad(logit, k)
        if i >= args.warmup:
            deploy_t.keep()
        if i < len(deploy_kp):
            checksum += float(logit) + float(grad.abs().sum())

    # (b) training
    model.requires_grad_(True)
    opt = torch.optim.Adam(model.leaves, lr=1e-4)
    train_t, sampling_t = Timer(), Timer()
    for i in range(args.warmup + args.reps):
        with train_t:
            loss = train_step(model, opt, scenes, kp, labels, 2.5, cfg, args.sub_batch)
        if i >= args.warmup:
            train_t.keep()
        if not math.isfinite(loss):
            raise RuntimeError(f"training loss is not finite at step {i}: {loss}")
    for i in range(args.warmup + max(5, args.reps // 5)):
        with sampling_t:
            for clouds_t, clouds_n in scenes:
                for c, p, pn in zip(STATIC, clouds_t, clouds_n):
                    if p.shape[0]:
                        sample_cloud(pn, p, cfg)
        if i >= args.warmup:
            sampling_t.keep()

    counts = enc["counts"]
    print(json.dumps({
        "bench": "torch_graph", "torch_version": torch.__version__, "threads": torch.get_num_threads(),
        "preset": args.preset, "dtype": "float32", "parameters": model.num_parameters(),
        "scene": {"target_points": int(scenes[0][0][0].shape[0]), "obstacle_points": int(scenes[0][0][1].shape[0]),
                  "keypoints": R, "nodes": counts, "source": args.scene or "synthetic"},
        "deploy_ms": stats(deploy_t.wall, deploy_t.cpu), "train_ms": stats(train_t.wall, train_t.cpu),
        "train_sampling_ms": stats(sampling_t.wall, sampling_t.cpu), "encode_ms": stats(enc_t.wall, enc_t.cpu),
        "train_batch": {"scenes": 4, "configurations_per_scene": 8, "sub_batch": args.sub_batch},
        "allocator": args.allocator, "blas": blas_info(), "final_loss": loss,
        "deploy_checksum": checksum, "check": check,
    }))
    return 0


if __name__ == "__main__":
    sys.exit(main())
