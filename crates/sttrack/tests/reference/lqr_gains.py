#!/usr/bin/env python3
"""Reference LQR gains for sttrack's lateral controller, computed independently of the Rust code.

Model: the Rajamani error model [e, e_dot, e_psi, e_psi_dot] with per-axle cornering
stiffnesses, optionally augmented with the steering lag state delta (d/dt delta = (u - delta)/tau).
Discretisation: exact zero-order hold via scipy.linalg.expm of the block matrix [[A, B], [0, 0]]*h
(Van Loan). Riccati: scipy.linalg.solve_discrete_are. Gain K = (R + B'XB)^-1 B'XA.

Run:  python3 lqr_gains.py > lqr_gains.json   (scipy >= 1.10)
"""
import json

import numpy as np
import scipy
from scipy.linalg import expm, solve_discrete_are

VEHICLES = {
    # sttrack `default` mid-size car
    "default": dict(m=1500.0, iz=2500.0, lf=1.2, lr=1.5, cf=110000.0, cr=130000.0, tau=0.2),
    # Apollo-style Lincoln MKZ: corner masses 4 x 520 kg, wheelbase 2.8448 m
    "lincoln-mkz": dict(m=2080.0, iz=1.4224**2 * 2080.0, lf=1.4224, lr=1.4224,
                        cf=155494.663, cr=155494.663, tau=0.2),
}
Q = [1.0, 0.0, 1.0, 0.0]
Q_STEER = 0.0
R = 10.0
SPEEDS = [1.0, 5.0, 10.0, 20.0, 30.0]
PERIODS = [0.01, 0.1]


def error_model(p, v):
    m, iz, lf, lr, cf, cr = p["m"], p["iz"], p["lf"], p["lr"], p["cf"], p["cr"]
    a = np.array([
        [0.0, 1.0, 0.0, 0.0],
        [0.0, -(cf + cr) / (m * v), (cf + cr) / m, (cr * lr - cf * lf) / (m * v)],
        [0.0, 0.0, 0.0, 1.0],
        [0.0, (cr * lr - cf * lf) / (iz * v), (cf * lf - cr * lr) / iz,
         -(cf * lf * lf + cr * lr * lr) / (iz * v)],
    ])
    b = np.array([[0.0], [cf / m], [0.0], [cf * lf / iz]])
    return a, b


def augmented(p, v):
    a4, b4 = error_model(p, v)
    a = np.zeros((5, 5))
    a[:4, :4] = a4
    a[:4, 4:5] = b4
    a[4, 4] = -1.0 / p["tau"]
    b = np.zeros((5, 1))
    b[4, 0] = 1.0 / p["tau"]
    return a, b


def zoh(a, b, h):
    n, m = b.shape
    blk = np.zeros((n + m, n + m))
    blk[:n, :n] = a
    blk[:n, n:] = b
    e = expm(blk * h)
    return e[:n, :n], e[:n, n:]


def main():
    out = {"scipy": scipy.__version__, "q": Q, "q_steer": Q_STEER, "r": R, "cases": []}
    for name, p in VEHICLES.items():
        for h in PERIODS:
            for v in SPEEDS:
                for aug in (False, True):
                    a, b = augmented(p, v) if aug else error_model(p, v)
                    ad, bd = zoh(a, b, h)
                    q = np.diag(Q + ([Q_STEER] if aug else []))
                    r = np.array([[R]])
                    x = solve_discrete_are(ad, bd, q, r)
                    k = np.linalg.solve(r + bd.T @ x @ bd, bd.T @ x @ ad)
                    out["cases"].append({
                        "vehicle": name, "dt": h, "v": v, "actuator_state": aug,
                        "k": [float(z) for z in k.ravel()],
                    })
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
