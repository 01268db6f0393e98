#!/usr/bin/env python3
"""Identification end to end: `stewart-opt identify` (the CLI, a fresh
process per run) against scipy's `least_squares` ('lm', analytic Jacobian,
in-process) on the same data, timed in the same run.

The baseline is the seed's Case 2 fit (eqs. 5.3-5.12): 42 conventional
parameters, the pose residual (measured pose against forward kinematics of
the readings, plate-frame error (dp, dr)), forward kinematics by Newton's
method from the measured pose, the analytic identification Jacobian
`blockdiag(R^T, R^T) J_m^-1 dr/du` (the crate's), vectorised with numpy.
Only `least_squares` itself is timed for scipy (no imports, no file
reading); the CLI is timed as a whole process (start, parsing, solve,
output) with `--no-report --json`.

    python3 benches/baseline/identify_scipy.py [path/to/stewart-opt] [runs] [other/stewart-opt ...]

Prints one JSON object: medians and minima (ms), the ratios and the
parameter errors of both fits against problems/calibration_case2/truth.toml.
The runs are interleaved (one scipy call, then one process of each command,
repeated), so that a change of the machine's load hits all alike; besides
the default identify (noise estimated) each binary also runs with the noise
given (one pass) and as a bare `platform --json` process, and `/bin/true`
is timed the same way (the cost of starting any process from Python).
"""
import json
import os
import subprocess
import sys
import time

import numpy as np
from scipy.optimize import least_squares

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
EXE = sys.argv[1] if len(sys.argv) > 1 else os.path.join(ROOT, "target/release/stewart-opt")
RUNS = int(sys.argv[2]) if len(sys.argv) > 2 else 21
PLATFORM = os.path.join(ROOT, "problems/fau.toml")
DATA = os.path.join(ROOT, "problems/calibration_case2/measurements.csv")
TRUTH = os.path.join(ROOT, "problems/calibration_case2/truth.toml")


def rot_rpy(roll, pitch, yaw):
    """R = Rz(roll) Ry(pitch) Rx(yaw), radians (the crate's convention)."""
    cz, sz = np.cos(roll), np.sin(roll)
    cy, sy = np.cos(pitch), np.sin(pitch)
    cx, sx = np.cos(yaw), np.sin(yaw)
    rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    rx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    return rz @ ry @ rx


def exp_so3(w):
    """Batch Rodrigues: w (n, 3) -> (n, 3, 3)."""
    th = np.linalg.norm(w, axis=1)[:, None, None]
    k = np.zeros((w.shape[0], 3, 3))
    k[:, 0, 1], k[:, 0, 2], k[:, 1, 2] = -w[:, 2], w[:, 1], -w[:, 0]
    k[:, 1, 0], k[:, 2, 0], k[:, 2, 1] = w[:, 2], -w[:, 1], w[:, 0]
    small = th < 1e-12
    a = np.where(small, 1.0, np.sin(th) / np.where(small, 1.0, th))
    b = np.where(small, 0.5, (1 - np.cos(th)) / np.where(small, 1.0, th) ** 2)
    return np.eye(3)[None] + a * k + b * (k @ k)


def load():
    out = subprocess.run([EXE, "platform", PLATFORM, "--json"], capture_output=True, text=True, check=True)
    p = json.loads(out.stdout)
    u0 = np.concatenate([np.array(p["base_joints"]).ravel(), np.array(p["plate_joints"]).ravel(), np.zeros(6)])
    rows = np.loadtxt(DATA, delimiter=",", skiprows=1)
    q = rows[:, 0:3]
    r = np.stack([rot_rpy(*np.radians(a)) for a in rows[:, 3:6]])
    d = rows[:, 6:12]
    truth = {}
    for line in open(TRUTH):
        if "=" in line and not line.startswith("#"):
            k, v = [s.strip() for s in line.split("=", 1)]
            try:
                truth[k] = float(v)
            except ValueError:
                pass
    names = [f"{c}{i}{x}" for c in "bp" for i in range(1, 7) for x in "xyz"] + [f"off{i}" for i in range(1, 7)]
    return u0, q, r, d, np.array([truth[n] for n in names])


def legs(u, q, r):
    b = u[:18].reshape(6, 3)
    p = u[18:36].reshape(6, 3)
    rp = np.einsum("nij,kj->nki", r, p)  # (n, 6, 3)
    l = rp + q[:, None, :] - b[None]
    return l, rp


def fk(u, d, q, r):
    """Newton on the readings from the measured poses: (q, R, unit legs, R p)."""
    q, r = q.copy(), r.copy()
    off = u[36:]
    for _ in range(20):
        l, rp = legs(u, q, r)
        n = np.linalg.norm(l, axis=2)
        res = n - off[None] - d
        un = l / n[..., None]
        jm = np.concatenate([un, np.cross(rp, un)], axis=2)  # (n, 6, 6)
        t = -np.linalg.solve(jm, res[..., None])[..., 0]
        q = q + t[:, :3]
        r = exp_so3(t[:, 3:]) @ r
        if np.abs(res).max() < 1e-13:
            break
    l, rp = legs(u, q, r)
    un = l / np.linalg.norm(l, axis=2)[..., None]
    return q, r, un, rp


def make(q_m, r_m, d):
    def residual(u):
        q, r, _, _ = fk(u, d, q_m, r_m)
        rt = np.transpose(r, (0, 2, 1))
        dp = np.einsum("nij,nj->ni", rt, q_m - q)
        dr = rt @ r_m
        w = 0.5 * np.stack([dr[:, 2, 1] - dr[:, 1, 2], dr[:, 0, 2] - dr[:, 2, 0], dr[:, 1, 0] - dr[:, 0, 1]], axis=1)
        return np.concatenate([dp, w], axis=1).ravel()

    def jacobian(u):
        q, r, un, rp = fk(u, d, q_m, r_m)
        n = q.shape[0]
        jm = np.concatenate([un, np.cross(rp, un)], axis=2)
        dru = np.zeros((n, 6, 42))  # d readings / du at the pose
        for i in range(6):
            dru[:, i, 3 * i:3 * i + 3] = -un[:, i]
            dru[:, i, 18 + 3 * i:18 + 3 * i + 3] = np.einsum("nj,njk->nk", un[:, i], r)
            dru[:, i, 36 + i] = -1.0
        dt = -np.linalg.solve(jm, dru)  # twist of the model pose per du
        rt = np.transpose(r, (0, 2, 1))
        je = np.concatenate([-rt @ dt[:, :3], -rt @ dt[:, 3:]], axis=1)
        return je.reshape(6 * n, 42)

    return residual, jacobian


def main():
    u0, q, r, d, truth = load()
    residual, jacobian = make(q, r, d)
    exes = [EXE] + sys.argv[3:]
    given = ["--noise-position", "0.0001155", "--noise-rotation-deg", "0.016454"]
    cmds = {"/bin/true": ["/bin/true"]}
    for i, exe in enumerate(exes):
        tag = "" if i == 0 else f"[{i}] "
        cmds[f"{tag}identify"] = [exe, "identify", PLATFORM, DATA, "--no-report", "--json"]
        cmds[f"{tag}identify, noise given"] = cmds[f"{tag}identify"] + given
        cmds[f"{tag}platform --json"] = [exe, "platform", PLATFORM, "--json"]
    times = {"scipy": []}
    times.update({k: [] for k in cmds})
    res, docs = None, {}
    for _ in range(RUNS):
        t0 = time.perf_counter()
        res = least_squares(residual, u0, jac=jacobian, method="lm", xtol=1e-12, ftol=1e-12)
        times["scipy"].append(time.perf_counter() - t0)
        for k, cmd in cmds.items():
            t0 = time.perf_counter()
            out = subprocess.run(cmd, capture_output=True, text=True)
            times[k].append(time.perf_counter() - t0)
            if k.endswith("identify"):
                docs[k] = json.loads(out.stdout)
    names = [f"{c}{i}{x}" for c in "bp" for i in range(1, 7) for x in "xyz"] + [f"off{i}" for i in range(1, 7)]
    med = {k: 1e3 * float(np.median(v)) for k, v in times.items()}
    mins = {k: 1e3 * float(np.min(v)) for k, v in times.items()}
    print(json.dumps({
        "data": os.path.relpath(DATA, ROOT),
        "runs": RUNS,
        "binaries": exes,
        "scipy_nfev": int(res.nfev),
        "scipy_status": int(res.status),
        "median_ms": med,
        "min_ms": mins,
        "ratio_to_scipy_median": {k: med[k] / med["scipy"] for k in med},
        "ratio_to_scipy_min": {k: mins[k] / mins["scipy"] for k in mins},
        "status": {k: d["status"] for k, d in docs.items()},
        "iterations": {k: d["iterations"] for k, d in docs.items()},
        "parameter_error_in": dict(
            {"scipy_unweighted": 12 * float(np.linalg.norm(res.x - truth))},
            **{k: 12 * float(np.linalg.norm(np.array([d["parameters"][n] for n in names]) - truth)) for k, d in docs.items()}),
    }, indent=2))


if __name__ == "__main__":
    main()
