#!/usr/bin/python3
"""PyTorch reference for the behaviour-cloning policy network and its loss (learning/policy_model.h,
docs/network.md "Policy network (behaviour-cloned skills)").

Regenerate (from the repository root, with Debian's python3-torch; takes about a second):

    /usr/bin/python3 tests/learning/make_torch_policy_reference.py

It writes tests/learning/data/torch_policy_reference.json (read by tests/learning/torch_reference_test.cpp,
TorchReference.Policy) in the format of make_torch_reference.py (whose set abstraction, MLP, parameter
store, rounding and writer it reuses) and prints its size. float64, torch.manual_seed(0), one thread.

One block, `policy`: a tiny policy over a 3-step sequence from the zero state. Per step the cloud times
pos_scale goes through SA1, SA2, the global layer (MLP on [c2, f2], max over rows), then torch.nn.LSTMCell
(called with the store's tensors as its weight_ih, weight_hh, bias_ih, bias_hh), then the three heads in
their units: t = translation_unit * head_translation(h), x = rotation_unit * head_rotation(h) + (1, 0, 0, 0,
1, 0) (the identity offset), R = [b1 b2 b3] by COLUMNS (Zhou et al.; pytorch3d's rotation_6d_to_matrix
returns the transpose). The units are neither 1 nor PolicyConfig's defaults (0.01, 0.1), so the fixture
tells a missing or a hard-wired unit apart. Loss = sum_t alpha * mean_g |R x_g + t - (R* x_g + t*)|_1 +
beta * BCEWithLogits(z, y, pos_weight); gradients are torch autograd (torch's abs has gradient 0 at 0).

Self-checks: the LSTM cell against its equations written out, R orthonormal with det 1 and equal to the
transpose of the row-stacked (pytorch3d) construction, and torch.autograd.gradcheck of the loss in the
LSTM and head parameters and in SA2's first layer.
"""

import os
import sys

import torch

sys.dont_write_bytecode = True  # no __pycache__ beside the sources
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import make_torch_reference as ref  # noqa: E402

DTYPE = ref.DTYPE

CONFIG = {"pos_scale": 10.0, "m1": 12, "r1": 0.03, "k1": 4, "sa1": [6, 8], "m2": 5, "r2": 0.08, "k2": 3,
          "sa2": [8, 9], "global": [10, 12], "hidden": 7, "translation_unit": 0.05, "rotation_unit": 0.3}
LOSS = {"alpha": 1.0, "beta": 0.7, "pos_weight": 10.0}
IDENTITY_6D = (1.0, 0.0, 0.0, 0.0, 1.0, 0.0)


def add_policy(store, cfg):
    # registration order of PolicyNetwork: sa1, sa2, global, lstm, heads
    ref.add_mlp(store, "sa1.mlp", [3] + cfg["sa1"])
    ref.add_mlp(store, "sa2.mlp", [3 + cfg["sa1"][-1]] + cfg["sa2"])
    ref.add_mlp(store, "global", [3 + cfg["sa2"][-1]] + cfg["global"])
    f, h = cfg["global"][-1], cfg["hidden"]
    store.add("lstm.weight_ih", ref.glorot(4 * h, f))
    store.add("lstm.weight_hh", ref.glorot(4 * h, h))
    store.add("lstm.bias_ih", ref.small_bias(4 * h))
    store.add("lstm.bias_hh", ref.small_bias(4 * h))
    for name, n in (("head_translation", 3), ("head_rotation", 6), ("head_gripper", 1)):
        ref.add_linear(store, name, h, n)


def encode(store, cfg, cloud):
    # one step's cloud (N, 3) in metres -> x (F)
    s = cfg["pos_scale"]
    p = cloud * s
    m1 = min(cfg["m1"], p.shape[0])
    _, c1, _, f1 = ref.set_abstraction(store, "sa1", [3] + cfg["sa1"], p, None, m1, cfg["r1"] * s, cfg["k1"])
    m2 = min(cfg["m2"], m1)
    _, c2, _, f2 = ref.set_abstraction(store, "sa2", [3 + cfg["sa1"][-1]] + cfg["sa2"], c1, f1, m2,
                                       cfg["r2"] * s, cfg["k2"])
    g = ref.mlp(store, "global", [3 + cfg["sa2"][-1]] + cfg["global"], torch.cat([c2, f2], dim=1),
                record="policy_relu_preactivation")
    if g.shape[0] > 1:
        top2 = torch.topk(g.detach(), 2, dim=0).values
        ref.note_margin("policy_global_max_gap", (top2[0] - top2[1]).min())
    return g.max(dim=0).values


def lstm_cell(store, cfg, x, h, c):
    # torch.nn.LSTMCell itself, with the store's tensors as its parameters
    cell = torch.nn.LSTMCell(cfg["global"][-1], cfg["hidden"], dtype=DTYPE)
    params = {k: store[f"lstm.{k}"] for k in ("weight_ih", "weight_hh", "bias_ih", "bias_hh")}
    h1, c1 = torch.nn.utils.stateless.functional_call(cell, params, (x[None], (h[None], c[None])))
    return h1[0], c1[0]


def lstm_cell_equations(store, x, h, c):
    z = (store["lstm.weight_ih"] @ x + store["lstm.bias_ih"]
         + store["lstm.weight_hh"] @ h + store["lstm.bias_hh"])
    i, f, g, o = z.chunk(4)
    c1 = torch.sigmoid(f) * c + torch.sigmoid(i) * torch.tanh(g)
    return torch.sigmoid(o) * torch.tanh(c1), c1


def rotation_6d(x):
    # columns [b1 b2 b3] (Zhou et al.)
    a1, a2 = x[:3], x[3:]
    b1 = a1 / a1.norm()
    u = a2 - (b1 @ a2) * b1
    b2 = u / u.norm()
    b3 = torch.cross(b1, b2, dim=0)
    return torch.stack([b1, b2, b3], dim=1)


def rotation_6d_rows_pytorch3d(x):
    # pytorch3d.transforms.rotation_6d_to_matrix (rows b1, b2, b3), written out: it is not installed here
    a1, a2 = x[:3], x[3:]
    b1 = torch.nn.functional.normalize(a1, dim=-1)
    b2 = torch.nn.functional.normalize(a2 - (b1 * a2).sum(-1, keepdim=True) * b1, dim=-1)
    return torch.stack((b1, b2, torch.cross(b1, b2, dim=-1)), dim=-2)


def forward(store, cfg, clouds, targets, gripper_points, loss_cfg, checks=False):
    h_dim = cfg["hidden"]
    h = torch.zeros(h_dim, dtype=DTYPE)
    c = torch.zeros(h_dim, dtype=DTYPE)
    out = {k: [] for k in ("features", "h", "c", "translation", "rot6d", "rotation", "logit")}
    pose_sum, bce_sum = 0, 0
    offset = torch.tensor(IDENTITY_6D, dtype=DTYPE)
    for cloud, (t_star, r_star, y) in zip(clouds, targets):
        x = encode(store, cfg, cloud)
        h_next, c_next = lstm_cell(store, cfg, x, h, c)
        if checks:
            he, ce = lstm_cell_equations(store, x, h, c)
            ref.check_close("LSTMCell vs its equations (h)", h_next, he)
            ref.check_close("LSTMCell vs its equations (c)", c_next, ce)
        h, c = h_next, c_next
        t = cfg["translation_unit"] * ref.linear(store, "head_translation", h[None])[0]
        x6 = cfg["rotation_unit"] * ref.linear(store, "head_rotation", h[None])[0] + offset
        z = ref.linear(store, "head_gripper", h[None])[0]
        R = rotation_6d(x6)
        if checks:
            ref.check_close("R^T R = I", R.T @ R, torch.eye(3, dtype=DTYPE))
            ref.check_close("det R = 1", torch.det(R), torch.tensor(1.0, dtype=DTYPE))
            ref.check_close("columns = pytorch3d's rows transposed", R, rotation_6d_rows_pytorch3d(x6).T)
        pred = gripper_points @ R.T + t
        expert = gripper_points @ r_star.T + t_star
        ref.note_margin("policy_l1_residual", (pred - expert).detach().abs().min())
        pose = (pred - expert).abs().sum(dim=1).mean()
        bce = ref.bce_with_logits(z, torch.tensor([y], dtype=DTYPE), loss_cfg["pos_weight"])
        pose_sum = pose_sum + pose
        bce_sum = bce_sum + bce
        for k, v in (("features", x), ("h", h), ("c", c), ("translation", t), ("rot6d", x6),
                     ("rotation", R.reshape(-1)), ("logit", z)):
            out[k].append(v)
    loss = loss_cfg["alpha"] * pose_sum + loss_cfg["beta"] * bce_sum
    result = {k: torch.stack(v) for k, v in out.items()}
    result["logit"] = result["logit"].reshape(-1)
    result.update({"pose_sum": pose_sum.reshape(1), "bce_sum": bce_sum.reshape(1), "loss": loss.reshape(1)})
    return result


def random_rotation(angle_max):
    axis = torch.randn(3, dtype=DTYPE)
    axis = axis / axis.norm()
    angle = (torch.rand(1, dtype=DTYPE) * 2 - 1) * angle_max
    k = torch.tensor([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]], dtype=DTYPE)
    return torch.eye(3, dtype=DTYPE) + torch.sin(angle) * k + (1 - torch.cos(angle)) * (k @ k)


def make_policy():
    cfg = CONFIG
    counts = [30, 25, 35]
    clouds = []
    for n in counts:  # the object ahead of the gripper: x, y in [-5, 5] cm, z in [10, 20] cm
        xy = torch.rand(n, 2, dtype=DTYPE) * 0.1 - 0.05
        z = torch.rand(n, 1, dtype=DTYPE) * 0.1 + 0.1
        clouds.append(ref.rounded(torch.cat([xy, z], dim=1)))
    labels = [0.0, 1.0, 1.0]
    targets = []
    for y in labels:
        r = ref.rounded(random_rotation(0.3))
        t = ref.rounded((torch.rand(3, dtype=DTYPE) * 2 - 1) * 0.03)
        targets.append((t, r, y))
    gripper_points = torch.tensor([[0, 0, 0], [0.04, 0, 0.05], [-0.04, 0, 0.05], [0.04, 0, 0.1],
                                   [-0.04, 0, 0.1]], dtype=DTYPE)
    store = ref.ParameterStore()
    add_policy(store, cfg)
    out = forward(store, cfg, clouds, targets, gripper_points, LOSS, checks=True)
    out["loss"].sum().backward()

    names = [n for n in store.tensors if n.startswith(("lstm.", "head_", "sa2.mlp.0."))]
    leaves = [store[n].detach().clone().requires_grad_(True) for n in names]

    def loss_of(*p):
        st = ref.ParameterStore()
        st.tensors = dict(store.tensors)
        st.tensors.update({n: v for n, v in zip(names, p)})
        return forward(st, cfg, clouds, targets, gripper_points, LOSS)["loss"]

    ref.gradcheck(loss_of, tuple(leaves))

    inputs = {f"cloud_{i}": c for i, c in enumerate(clouds)}
    inputs["gripper_points"] = gripper_points
    for i, (t, r, _) in enumerate(targets):
        inputs[f"target_translation_{i}"] = t
        inputs[f"target_rotation_{i}"] = r
    inputs["target_gripper"] = torch.tensor(labels, dtype=DTYPE)
    config = dict(cfg)
    config.update(LOSS)
    config.update({"steps": len(clouds), "initial_state": "zeros", "rot6d_offset": list(IDENTITY_6D),
                   "rotation_layout": "R = [b1 b2 b3] (columns), output:rotation row-major (T, 9)",
                   "loss": "output:loss = alpha * sum_t pose_t + beta * sum_t bce_t"})
    return {"config": config, "tensors": ref.block_tensors(store, inputs, out, {}, [])}


def main():
    torch.set_num_threads(1)
    torch.manual_seed(0)
    fixture = {"format": "wts-torch-reference-1", "torch_version": torch.__version__,
               "blocks": {"policy": make_policy()}}
    path = os.path.join(os.path.dirname(os.path.abspath(__file__)), "data", "torch_policy_reference.json")
    size = ref.write_fixture(path, fixture)
    for name, value in sorted(ref.margins.items()):
        print(f"margin {name}: {value:.3g}")
    block = fixture["blocks"]["policy"]
    numbers = sum(len(t["data"]) for t in block["tensors"].values())
    print(f"policy: {len(block['tensors'])} tensors, {numbers} numbers")
    print(f"wrote {os.path.relpath(path)}: {size} bytes ({size / 1024:.1f} KiB)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
