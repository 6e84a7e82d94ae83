#!/usr/bin/python3
"""PyTorch reference for the affordance network's three building blocks and the Generative baseline's CVAE
(docs/network.md).

Regenerate (from the repository root, with Debian's python3-torch; takes a few seconds):

    /usr/bin/python3 tests/learning/make_torch_reference.py

It writes tests/learning/data/torch_reference.json (read by tests/learning/torch_reference_test.cpp) and
prints its size. Plain PyTorch (no PyG), float64, torch.manual_seed(0), one thread: a rerun gives the same
bytes. Blocks (docs/network.md, "The PyTorch reference fixture"):

  set_abstraction    FPS from index 0, ball query (first K in index order, padded with the first found),
                     shared MLP with a plain last layer, max pool; L = sum(out * upstream:out).
  hetero_gatv2       gat1 (to_hetero GATv2 over the 9 fully connected relations, self edges in same-type
                     relations), ReLU, gat2; L = sum_t sum(out_t * upstream:out_t).
  attention_pooling  attention pooling per node type, summed, then the head; L = BCEWithLogits(logit, 1, 2.5).
  cvae               the Generative baseline's conditional VAE (learning/cvae.h): the cloud encoder (SA1 + SA2
                     per cloud, global max, mean points), `enc`, the reparameterisation at fixed eps, `dec`;
                     L = sum_s |q_n hat - q_n|^2 + beta KL.

Gradients are torch autograd. Parameters are Glorot-uniform, biases small random (not zero, so that bias
gradients are exercised). Parameters, inputs and upstream weights are rounded to 5 decimals before use, so
that their short decimal text is exactly the double both torch and the C++ test compute with; outputs and
gradients are written with Python's shortest round-trip repr (exact doubles).

Self-checks (cheap, run every time; the script fails loudly if one does not hold):
  - FPS and ball query against naive loops;
  - the dense per-relation GATv2 against a per-edge loop implementation;
  - attention pooling against a per-node loop;
  - torch.autograd.gradcheck of each block's loss on a few inputs;
  - margins that make the fixture robust for an independent implementation (no near-ties in FPS, no point
    within 1e-9 of a ball radius) are printed, together with the smallest |pre-activation| of every kink
    (ReLU, LeakyReLU, max), which bounds the finite-difference step a gradient check may use.
"""

import json
import math
import os
import sys

import torch

DTYPE = torch.float64
NODE_TYPES = ("target", "obstacle", "robot")
RELATIONS = [(s, d) for s in NODE_TYPES for d in NODE_TYPES]  # src-major, docs/network.md
NEGATIVE_SLOPE = 0.2
SOFTMAX_EPS = 1e-16
ROUND_DECIMALS = 5

margins = {}  # name -> smallest distance to a discontinuity or kink (printed at the end)
recording = [True]  # off while gradcheck perturbs the inputs


def note_margin(name, value):
    if not recording[0]:
        return
    value = float(value)
    margins[name] = min(margins.get(name, math.inf), value)


# ---------------------------------------------------------------------------------------------------------
# Parameters


class ParameterStore:
    """Ordered name -> tensor (leaf, requires_grad), in registration order (the contract's order)."""

    def __init__(self):
        self.tensors = {}

    def add(self, name, tensor):
        if name in self.tensors:
            raise RuntimeError(f"duplicate parameter name {name}")
        t = rounded(tensor).requires_grad_(True)
        self.tensors[name] = t
        return t

    def __getitem__(self, name):
        return self.tensors[name]


def rounded(t):
    return torch.round(t.to(DTYPE) * 10**ROUND_DECIMALS) / 10**ROUND_DECIMALS


def glorot(out_dim, in_dim):
    # PyG's glorot: U(-a, a), a = sqrt(6 / (fan_in + fan_out)) over the last two dims.
    a = math.sqrt(6.0 / (in_dim + out_dim))
    return (torch.rand(out_dim, in_dim, dtype=DTYPE) * 2 - 1) * a


def small_bias(n):
    return (torch.rand(n, dtype=DTYPE) * 2 - 1) * 0.1


def add_linear(store, prefix, c_in, c_out, bias=True):
    store.add(f"{prefix}.weight", glorot(c_out, c_in))
    if bias:
        store.add(f"{prefix}.bias", small_bias(c_out))


def linear(store, prefix, x, bias=True):
    # x (N, in) -> (N, out); y = x W^T + b
    y = x @ store[f"{prefix}.weight"].T
    if bias:
        y = y + store[f"{prefix}.bias"]
    return y


def add_mlp(store, prefix, dims):
    for i in range(len(dims) - 1):
        add_linear(store, f"{prefix}.{i}", dims[i], dims[i + 1])


def mlp(store, prefix, dims, x, record=None):
    # Linear, ReLU, ..., Linear (plain last layer). x (..., dims[0]) -> (..., dims[-1])
    for i in range(len(dims) - 1):
        x = linear(store, f"{prefix}.{i}", x)
        if i + 1 < len(dims) - 1:
            if record is not None:
                note_margin(record, x.detach().abs().min())
            x = torch.relu(x)
    return x


# ---------------------------------------------------------------------------------------------------------
# Block 1: set abstraction


def farthest_point_sampling(pos, m):
    # pos (N, 3) -> (m) indices; start at 0, squared distances, ties to the lowest index (torch.argmax
    # returns the first maximal value).
    n = pos.shape[0]
    idx = torch.zeros(m, dtype=torch.long)
    dist = torch.full((n,), math.inf, dtype=DTYPE)
    last = 0
    for k in range(1, m):
        dist = torch.minimum(dist, ((pos - pos[last]) ** 2).sum(1))
        top2 = torch.topk(dist, 2).values
        note_margin("fps_argmax_gap", top2[0] - top2[1])
        last = int(torch.argmax(dist))
        idx[k] = last
    return idx


def farthest_point_sampling_naive(pos, m):
    p = pos.tolist()
    n = len(p)
    d = [math.inf] * n
    out = [0]
    for _ in range(1, m):
        last = p[out[-1]]
        for j in range(n):
            d[j] = min(d[j], sum((p[j][c] - last[c]) ** 2 for c in range(3)))
        best = 0
        for j in range(1, n):
            if d[j] > d[best]:
                best = j
        out.append(best)
    return out


def ball_query(pos, centroids, r, k):
    # pos (N, 3), centroids (M, 3) -> (M, k) indices: the first k points in index order with |p - c| < r,
    # padded by repeating the first found.
    n = pos.shape[0]
    d2 = ((centroids[:, None, :] - pos[None, :, :]) ** 2).sum(-1)  # (M, N)
    note_margin("ball_radius_gap", (d2.sqrt() - r).abs().min())
    inside = d2 < r * r
    key = torch.where(inside, torch.arange(n).expand_as(d2), torch.full_like(d2, n, dtype=torch.long))
    first_k = torch.sort(key, dim=1).values[:, :k]  # (M, k), n where there are fewer than k
    first = first_k[:, :1].expand_as(first_k)
    return torch.where(first_k < n, first_k, first)


def ball_query_naive(pos, centroids, r, k):
    out = []
    for c in centroids.tolist():
        found = [j for j, p in enumerate(pos.tolist())
                 if math.sqrt(sum((p[a] - c[a]) ** 2 for a in range(3))) < r][:k]
        out.append(found + [found[0]] * (k - len(found)))
    return out


def set_abstraction(store, prefix, dims, pos, feat, m, r, k):
    # pos (N, 3), feat (N, C_in) or None -> centroid index (M), centroid pos (M, 3), out (M, C_out)
    idx = farthest_point_sampling(pos, m)
    cpos = pos[idx]  # (M, 3)
    nbr = ball_query(pos, cpos, r, k)  # (M, K)
    rel = pos[nbr] - cpos[:, None, :]  # (M, K, 3)
    h_in = rel if feat is None else torch.cat([rel, feat[nbr]], dim=-1)  # (M, K, 3 + C_in)
    h = mlp(store, f"{prefix}.mlp", dims, h_in, record="sa_relu_preactivation")  # (M, K, C_out)
    # max over distinct neighbours: gap between the best and the best other distinct point
    for i in range(h.shape[0]):
        distinct = sorted(set(nbr[i].tolist()))
        if len(distinct) > 1:
            hv = h[i].detach()[[nbr[i].tolist().index(j) for j in distinct]]  # (D, C)
            top2 = torch.topk(hv, 2, dim=0).values
            note_margin("sa_max_gap", (top2[0] - top2[1]).min())
    out = h.max(dim=1).values  # (M, C_out)
    return idx, cpos, nbr, out


# ---------------------------------------------------------------------------------------------------------
# Block 2: heterogeneous GATv2


def add_gatv2(store, prefix, c_src, c_dst, c):
    add_linear(store, f"{prefix}.lin_l", c_src, c)
    add_linear(store, f"{prefix}.lin_r", c_dst, c)
    add_linear(store, f"{prefix}.lin_edge", 3, c, bias=False)
    a = math.sqrt(6.0 / (1 + c))  # PyG glorot on att (1, heads, C)
    store.add(f"{prefix}.att", (torch.rand(c, dtype=DTYPE) * 2 - 1) * a)
    store.add(f"{prefix}.bias", small_bias(c))


def gatv2_dense(store, prefix, x_src, x_dst, pos_src, pos_dst):
    # Fully connected bipartite GATv2, one head. x_src (S, c_src), x_dst (D, c_dst), pos_* (., 3) -> (D, C)
    xl = linear(store, f"{prefix}.lin_l", x_src)  # (S, C)
    xr = linear(store, f"{prefix}.lin_r", x_dst)  # (D, C)
    e = pos_src[None, :, :] - pos_dst[:, None, :]  # (D, S, 3): source minus destination
    eps = linear(store, f"{prefix}.lin_edge", e, bias=False)  # (D, S, C)
    z = xr[:, None, :] + xl[None, :, :] + eps  # (D, S, C)
    note_margin("gat_leaky_preactivation", z.detach().abs().min())
    s = torch.nn.functional.leaky_relu(z, NEGATIVE_SLOPE) @ store[f"{prefix}.att"]  # (D, S)
    ex = torch.exp(s - s.max(dim=1, keepdim=True).values)  # (D, S)
    alpha = ex / (ex.sum(dim=1, keepdim=True) + SOFTMAX_EPS)  # (D, S)
    return alpha @ xl + store[f"{prefix}.bias"]  # (D, C)


def gatv2_naive(store, prefix, x_src, x_dst, pos_src, pos_dst):
    # The same layer, one edge at a time (self-check of gatv2_dense).
    wl, bl = store[f"{prefix}.lin_l.weight"], store[f"{prefix}.lin_l.bias"]
    wr, br = store[f"{prefix}.lin_r.weight"], store[f"{prefix}.lin_r.bias"]
    we, att, bias = store[f"{prefix}.lin_edge.weight"], store[f"{prefix}.att"], store[f"{prefix}.bias"]
    rows = []
    for i in range(x_dst.shape[0]):
        scores, msgs = [], []
        for j in range(x_src.shape[0]):
            xlj = wl @ x_src[j] + bl
            z = (wr @ x_dst[i] + br) + xlj + we @ (pos_src[j] - pos_dst[i])
            scores.append(torch.dot(att, torch.where(z > 0, z, NEGATIVE_SLOPE * z)))
            msgs.append(xlj)
        m = max(float(v) for v in scores)
        ex = [torch.exp(v - m) for v in scores]
        den = sum(ex) + SOFTMAX_EPS
        rows.append(sum(ex[j] / den * msgs[j] for j in range(len(msgs))) + bias)
    return torch.stack(rows)


def add_hetero_gatv2(store, layer, in_dims, c):
    for s, d in RELATIONS:
        add_gatv2(store, f"{layer}.{s}__{d}", in_dims[s], in_dims[d], c)


def hetero_gatv2(store, layer, x, pos, conv=gatv2_dense):
    # x[t] (n_t, c_t), pos[t] (n_t, 3) -> out[t] (n_t, C) = sum over the 3 relations into t (biases sum).
    out = {}
    for s, d in RELATIONS:
        y = conv(store, f"{layer}.{s}__{d}", x[s], x[d], pos[s], pos[d])
        out[d] = y if d not in out else out[d] + y
    return out


def hetero_net(store, x, pos, conv=gatv2_dense):
    x1 = hetero_gatv2(store, "gat1", x, pos, conv)
    for t in NODE_TYPES:
        note_margin("gat1_relu_preactivation", x1[t].detach().abs().min())
    x1 = {t: torch.relu(v) for t, v in x1.items()}
    return hetero_gatv2(store, "gat2", x1, pos, conv)


# ---------------------------------------------------------------------------------------------------------
# Block 3: attention pooling and the head


def add_pooling(store, c):
    for t in NODE_TYPES:
        add_linear(store, f"pool.{t}.gate", c, 1)
        add_linear(store, f"pool.{t}.theta", c, c)
    add_linear(store, "head", c, 1)


def attention_pooling(store, x):
    # x[t] (n_t, C) -> r (C) = sum_t sum_n softmax_n(gate_t(x_n)) theta_t(x_n)
    r = 0
    for t in NODE_TYPES:
        g = linear(store, f"pool.{t}.gate", x[t])[:, 0]  # (n_t)
        h = linear(store, f"pool.{t}.theta", x[t])  # (n_t, C)
        ex = torch.exp(g - g.max())
        r = r + (ex / (ex.sum() + SOFTMAX_EPS)) @ h  # (C)
    return r


def attention_pooling_naive(store, x):
    r = torch.zeros(store["head.weight"].shape[1], dtype=DTYPE)
    for t in NODE_TYPES:
        wg, bg = store[f"pool.{t}.gate.weight"], store[f"pool.{t}.gate.bias"]
        wt, bt = store[f"pool.{t}.theta.weight"], store[f"pool.{t}.theta.bias"]
        g = [float(wg[0] @ x[t][n] + bg[0]) for n in range(x[t].shape[0])]
        m = max(g)
        den = sum(math.exp(v - m) for v in g) + SOFTMAX_EPS
        for n in range(x[t].shape[0]):
            r = r + math.exp(g[n] - m) / den * (wt @ x[t][n] + bt)
    return r


def bce_with_logits(z, y, pos_weight):
    # l = -(w y log sigmoid(z) + (1 - y) log(1 - sigmoid(z))), log sigmoid(-z) = log(1 - sigmoid(z))
    return -(pos_weight * y * torch.nn.functional.logsigmoid(z)
             + (1 - y) * torch.nn.functional.logsigmoid(-z)).mean()


# ---------------------------------------------------------------------------------------------------------
# Fixture writing


def gradcheck(fn, leaves):
    recording[0] = False
    try:
        if not torch.autograd.gradcheck(fn, leaves):
            raise RuntimeError("self-check failed: gradcheck")
    finally:
        recording[0] = True


def check_close(name, a, b, tol=1e-12):
    a, b = torch.as_tensor(a, dtype=DTYPE), torch.as_tensor(b, dtype=DTYPE)
    err = float((a - b).abs().max()) if a.numel() else 0.0
    if a.shape != b.shape or not err <= tol * max(1.0, float(b.abs().max())):
        raise RuntimeError(f"self-check failed: {name} (shapes {tuple(a.shape)} vs {tuple(b.shape)}, "
                           f"max abs diff {err})")


def tensor_entry(t):
    t = t.detach().to(DTYPE)
    if not torch.isfinite(t).all():
        raise RuntimeError("non-finite value in the fixture")
    return {"shape": list(t.shape), "data": t.reshape(-1).tolist()}


def block_tensors(store, inputs, outputs, upstream, grad_inputs):
    tensors = {}
    for name, t in inputs.items():
        tensors[f"input:{name}"] = tensor_entry(t)
    for name, t in store.tensors.items():
        tensors[f"param:{name}"] = tensor_entry(t)
    for name, t in outputs.items():
        tensors[f"output:{name}"] = tensor_entry(t)
    for name, t in upstream.items():
        tensors[f"upstream:{name}"] = tensor_entry(t)
    for name, t in store.tensors.items():
        if t.grad is None:
            raise RuntimeError(f"parameter {name} received no gradient")
        tensors[f"grad:{name}"] = tensor_entry(t.grad)
    for name in grad_inputs:
        tensors[f"grad_input:{name}"] = tensor_entry(inputs[name].grad)
    return tensors


def make_set_abstraction():
    n, c_in, m, r, k = 64, 4, 16, 0.1, 8
    dims = [3 + c_in, 16, 16, 32]
    pos = rounded(torch.rand(n, 3, dtype=DTYPE) * 0.3)
    feat = rounded(torch.randn(n, c_in, dtype=DTYPE)).requires_grad_(True)
    store = ParameterStore()
    add_mlp(store, "sa.mlp", dims)
    idx, cpos, nbr, out = set_abstraction(store, "sa", dims, pos, feat, m, r, k)
    upstream = rounded(torch.randn(out.shape, dtype=DTYPE))
    (out * upstream).sum().backward()

    # self-checks
    if idx.tolist() != farthest_point_sampling_naive(pos, m):
        raise RuntimeError("self-check failed: FPS vs naive loop")
    if nbr.tolist() != ball_query_naive(pos, cpos, r, k):
        raise RuntimeError("self-check failed: ball query vs naive loop")
    counts = [len(set(row)) for row in nbr.tolist()]
    print(f"set_abstraction: distinct neighbours per centroid min {min(counts)} max {max(counts)} of {k}")
    params = list(store.tensors.values())
    gradcheck(
        lambda f, *p: set_abstraction(dict_store(store, p), "sa", dims, pos, f, m, r, k)[3],
        (feat.detach().clone().requires_grad_(True), *[q.detach().clone().requires_grad_(True) for q in params]))

    return {
        "config": {"M": m, "r": r, "K": k, "mlp": dims, "prefix": "sa", "fps_start": 0,
                   "loss": "sum(output:out * upstream:out)"},
        "tensors": block_tensors(store, {"pos": pos, "feat": feat},
                                 {"centroid_index": idx.to(DTYPE), "centroid_pos": cpos, "out": out},
                                 {"out": upstream}, ["feat"]),
    }


def dict_store(store, values):
    s = ParameterStore()
    s.tensors = dict(zip(store.tensors.keys(), values))
    return s


def make_hetero_gatv2():
    counts = {"target": 5, "obstacle": 6, "robot": 4}
    in_dims = {"target": 8, "obstacle": 8, "robot": 4}
    c = 16
    x = {
        "target": rounded(torch.randn(5, 8, dtype=DTYPE)).requires_grad_(True),
        "obstacle": rounded(torch.randn(6, 8, dtype=DTYPE)).requires_grad_(True),
        "robot": torch.eye(4, dtype=DTYPE),
    }
    pos = {t: rounded(torch.rand(counts[t], 3, dtype=DTYPE) - 0.5).requires_grad_(True) for t in NODE_TYPES}
    store = ParameterStore()
    add_hetero_gatv2(store, "gat1", in_dims, c)
    add_hetero_gatv2(store, "gat2", {t: c for t in NODE_TYPES}, c)
    out = hetero_net(store, x, pos)
    upstream = {t: rounded(torch.randn(counts[t], c, dtype=DTYPE)) for t in NODE_TYPES}
    sum((out[t] * upstream[t]).sum() for t in NODE_TYPES).backward()

    # self-checks: per-edge loops, and gradcheck of the loss w.r.t. inputs and gat2's target->robot relation
    with torch.no_grad():
        naive = hetero_net(store, x, pos, conv=gatv2_naive)
    for t in NODE_TYPES:
        check_close(f"hetero GATv2 out_{t} vs per-edge loop", out[t], naive[t])
    names = [n for n in store.tensors if n.startswith("gat2.target__robot.")]
    leaves = [x["target"], x["obstacle"], *[pos[t] for t in NODE_TYPES], *[store[n] for n in names]]
    leaves = [v.detach().clone().requires_grad_(True) for v in leaves]

    def loss_of(xt, xo, pt, po, pr, *p):
        s = ParameterStore()
        s.tensors = dict(store.tensors)
        s.tensors.update({n: v for n, v in zip(names, p)})
        o = hetero_net(s, {"target": xt, "obstacle": xo, "robot": x["robot"]},
                       {"target": pt, "obstacle": po, "robot": pr})
        return sum((o[t] * upstream[t]).sum() for t in NODE_TYPES)

    gradcheck(loss_of, tuple(leaves))

    inputs = {f"x_{t}": x[t] for t in NODE_TYPES}
    inputs.update({f"pos_{t}": pos[t] for t in NODE_TYPES})
    return {
        "config": {"node_types": list(NODE_TYPES), "counts": counts,
                   "relations": [f"{s}__{d}" for s, d in RELATIONS],
                   "gat1": {"in": in_dims, "out": c}, "gat2": {"in": {t: c for t in NODE_TYPES}, "out": c},
                   "activation_between": "relu", "negative_slope": NEGATIVE_SLOPE, "softmax_eps": SOFTMAX_EPS,
                   "edge_feature": "pos_src - pos_dst", "self_edges_in_same_type_relations": True,
                   "loss": "sum over types of sum(output:out_<type> * upstream:out_<type>)"},
        "tensors": block_tensors(store, inputs, {f"out_{t}": out[t] for t in NODE_TYPES},
                                 {f"out_{t}": upstream[t] for t in NODE_TYPES},
                                 ["x_target", "x_obstacle", "pos_target", "pos_obstacle", "pos_robot"]),
    }


def make_attention_pooling():
    counts = {"target": 5, "obstacle": 6, "robot": 4}
    c, y, pos_weight = 16, 1.0, 2.5
    x = {t: rounded(torch.randn(counts[t], c, dtype=DTYPE)).requires_grad_(True) for t in NODE_TYPES}
    store = ParameterStore()
    add_pooling(store, c)
    pooled = attention_pooling(store, x)  # (C)
    logit = linear(store, "head", pooled[None, :])[0]  # (1)
    loss = bce_with_logits(logit, torch.tensor([y], dtype=DTYPE), pos_weight)
    loss.backward()

    check_close("attention pooling vs per-node loop", pooled, attention_pooling_naive(store, x).detach())
    check_close("BCEWithLogits vs torch",
                loss, torch.nn.functional.binary_cross_entropy_with_logits(
                    logit, torch.tensor([y], dtype=DTYPE), pos_weight=torch.tensor([pos_weight], dtype=DTYPE)))
    leaves = [v.detach().clone().requires_grad_(True) for v in [*x.values(), *store.tensors.values()]]

    def loss_of(*v):
        xs = dict(zip(NODE_TYPES, v[:3]))
        s = dict_store(store, v[3:])
        z = linear(s, "head", attention_pooling(s, xs)[None, :])[0]
        return bce_with_logits(z, torch.tensor([y], dtype=DTYPE), pos_weight)

    gradcheck(loss_of, tuple(leaves))

    return {
        "config": {"node_types": list(NODE_TYPES), "counts": counts, "C": c, "label": y,
                   "pos_weight": pos_weight, "softmax_eps": SOFTMAX_EPS,
                   "loss": "BCEWithLogits(output:logit, label, pos_weight) (output:loss)"},
        "tensors": block_tensors(store, {f"x_{t}": x[t] for t in NODE_TYPES},
                                 {"pooled": pooled, "logit": logit, "loss": loss.reshape(1)}, {},
                                 [f"x_{t}" for t in NODE_TYPES]),
    }


# ---------------------------------------------------------------------------------------------------------
# Block 4: the CVAE of the Generative baseline


def lround(x):
    # C++ std::lround for x >= 0: halves away from zero (Python's round() rounds halves to even)
    return int(math.floor(x + 0.5))


def centroid_count(ratio, n, max_count):
    return max(1, min(lround(ratio * n), min(max_count, max(n, 1))))


def cvae_encode_cloud(store, name, pts, cfg):
    # SA1 + SA2 on one cloud (times pos_scale, radii with it), then the global max over the SA2 features (C)
    s = cfg["pos_scale"]
    p = pts * s
    a, b, c = cfg["a"], cfg["b"], cfg["C"]
    m1 = centroid_count(cfg["ratio1"], p.shape[0], cfg["max1"])
    _, c1, _, f1 = set_abstraction(store, f"sa_{name}.1", [3, a, a, b], p, None, m1, cfg["r1"] * s, cfg["K1"])
    m2 = centroid_count(cfg["ratio2"], m1, cfg["max2"])
    _, _, _, f2 = set_abstraction(store, f"sa_{name}.2", [3 + b, b, b, c], c1, f1, m2, cfg["r2"] * s, cfg["K2"])
    if f2.shape[0] > 1:
        top2 = torch.topk(f2.detach(), 2, dim=0).values
        note_margin("cvae_global_max_gap", (top2[0] - top2[1]).min())
    return f2.max(dim=0).values


def cvae_forward(store, cfg, target, obstacle, q, eps):
    dof, z_dim, h, c = cfg["dof"], cfg["Z"], cfg["G"], cfg["C"]
    lo = torch.tensor(cfg["q_lower"], dtype=DTYPE)
    hi = torch.tensor(cfg["q_upper"], dtype=DTYPE)
    cond = torch.cat([cvae_encode_cloud(store, "target", target, cfg),
                      cvae_encode_cloud(store, "obstacle", obstacle, cfg),
                      target.mean(dim=0), obstacle.mean(dim=0)])  # (2C + 6); mean points in metres
    n = q.shape[0]
    q_n = 2 * (q - lo) / (hi - lo) - 1  # (S, dof)
    enc = mlp(store, "enc", [dof + 2 * c + 6, h, h, 2 * z_dim],
              torch.cat([q_n, cond.expand(n, -1)], dim=1), record="cvae_relu_preactivation")
    mu, logvar = enc[:, :z_dim], enc[:, z_dim:]
    z = mu + torch.exp(0.5 * logvar) * eps
    q_hat_n = mlp(store, "dec", [z_dim + 2 * c + 6, h, h, dof],
                  torch.cat([z, cond.expand(n, -1)], dim=1), record="cvae_relu_preactivation")
    recon = ((q_hat_n - q_n) ** 2).sum()
    kl = 0.5 * (mu ** 2 + torch.exp(logvar) - 1 - logvar).sum()
    loss = recon + cfg["beta"] * kl
    q_hat = lo + (q_hat_n + 1) * (hi - lo) / 2
    return {"condition": cond, "mu": mu, "logvar": logvar, "z": z, "q_hat": q_hat,
            "recon": recon.reshape(1), "kl": kl.reshape(1), "loss": loss.reshape(1)}


def make_cvae():
    cfg = {"architecture": "cvae", "dof": 3, "Z": 2, "beta": 0.7, "ratio1": 0.25, "max1": 10, "r1": 0.12,
           "K1": 4, "ratio2": 0.5, "max2": 4, "r2": 0.3, "K2": 3, "a": 8, "b": 5, "C": 6, "G": 7,
           "pos_scale": 1.0, "q_lower": [-1.5, -2.0, -3.0], "q_upper": [1.5, 1.0, 3.0]}
    dof, z_dim, h, c, a, b = cfg["dof"], cfg["Z"], cfg["G"], cfg["C"], cfg["a"], cfg["b"]
    target = rounded(torch.rand(40, 3, dtype=DTYPE) * 0.25)
    obstacle = rounded(torch.rand(25, 3, dtype=DTYPE) * 0.3 + 0.1)
    lo = torch.tensor(cfg["q_lower"], dtype=DTYPE)
    hi = torch.tensor(cfg["q_upper"], dtype=DTYPE)
    q = rounded(lo + (hi - lo) * (0.1 + 0.8 * torch.rand(4, dof, dtype=DTYPE)))
    eps = rounded(torch.randn(4, z_dim, dtype=DTYPE))
    store = ParameterStore()
    for cloud in ("target", "obstacle"):  # RegisterCloudEncoder's order
        add_mlp(store, f"sa_{cloud}.1.mlp", [3, a, a, b])
        add_mlp(store, f"sa_{cloud}.2.mlp", [3 + b, b, b, c])
    add_mlp(store, "enc", [dof + 2 * c + 6, h, h, 2 * z_dim])
    add_mlp(store, "dec", [z_dim + 2 * c + 6, h, h, dof])
    out = cvae_forward(store, cfg, target, obstacle, q, eps)
    out["loss"].sum().backward()

    # self-checks: the KL closed form per dimension, and gradcheck of the loss in enc, dec and sa_target.2
    sigma = torch.exp(0.5 * out["logvar"].detach())
    kl_1d = (-torch.log(sigma) + 0.5 * (sigma ** 2 + out["mu"].detach() ** 2) - 0.5).sum()
    check_close("cvae KL vs the 1-d closed form", out["kl"].detach()[0], kl_1d)
    names = [n for n in store.tensors if n.startswith(("enc.", "dec.", "sa_target.2."))]
    leaves = [store[n].detach().clone().requires_grad_(True) for n in names]

    def loss_of(*p):
        st = ParameterStore()
        st.tensors = dict(store.tensors)
        st.tensors.update({n: v for n, v in zip(names, p)})
        return cvae_forward(st, cfg, target, obstacle, q, eps)["loss"]

    gradcheck(loss_of, tuple(leaves))

    config = dict(cfg)
    config["loss"] = "output:loss = recon + beta * kl, recon = sum (q_n hat - q_n)^2, " \
                     "kl = 1/2 sum (mu^2 + exp(logvar) - 1 - logvar); q_n = 2 (q - lo) / (hi - lo) - 1"
    config["condition"] = "[max f_target (C), max f_obstacle (C), mean target point (3, m), " \
                          "mean obstacle point (3, m)]"
    return {
        "config": config,
        "tensors": block_tensors(store, {"target": target, "obstacle": obstacle, "q": q, "eps": eps},
                                 out, {}, []),
    }


def write_fixture(path, fixture):
    # One tensor per line (readable diffs); compact separators; Python floats are shortest round-trip.
    def dump(v):
        return json.dumps(v, separators=(",", ":"), allow_nan=False)

    lines = ["{" + f'"format":{dump(fixture["format"])},"torch_version":{dump(fixture["torch_version"])},'
             + '"blocks":{']
    blocks = list(fixture["blocks"].items())
    for bi, (bname, block) in enumerate(blocks):
        lines.append(f'{dump(bname)}:{{"config":{dump(block["config"])},"tensors":{{')
        items = list(block["tensors"].items())
        for ti, (tname, t) in enumerate(items):
            lines.append(f"{dump(tname)}:{dump(t)}" + ("," if ti + 1 < len(items) else ""))
        lines.append("}}" + ("," if bi + 1 < len(blocks) else ""))
    lines.append("}}")
    text = "\n".join(lines) + "\n"
    json.loads(text)  # well-formed
    os.makedirs(os.path.dirname(path), exist_ok=True)
    tmp = path + ".tmp"
    with open(tmp, "w") as f:
        f.write(text)
    os.replace(tmp, path)
    return len(text.encode())


def main():
    torch.set_num_threads(1)
    torch.manual_seed(0)
    fixture = {
        "format": "wts-torch-reference-1",
        "torch_version": torch.__version__,
        "blocks": {
            "set_abstraction": make_set_abstraction(),
            "hetero_gatv2": make_hetero_gatv2(),
            "attention_pooling": make_attention_pooling(),
            "cvae": make_cvae(),
        },
    }
    path = os.path.join(os.path.dirname(os.path.abspath(__file__)), "data", "torch_reference.json")
    size = write_fixture(path, fixture)
    for name, value in sorted(margins.items()):
        print(f"margin {name}: {value:.3g}")
    for bname, block in fixture["blocks"].items():
        print(f"{bname}: {len(block['tensors'])} tensors, "
              f"{sum(len(t['data']) for t in block['tensors'].values())} numbers")
    print(f"wrote {os.path.relpath(path)}: {size} bytes ({size / 1024:.1f} KiB)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
