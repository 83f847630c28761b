#!/usr/bin/env python3
"""Reference LQR gains for sttrack's lateral controller, computed independently of the Rust code.

Model: the Rajamani error model [e, e_dot, e_psi, e_psi_dot] with per-axle cornering
stiffnesses, optionally augmented with the steering lag state delta (d/dt delta = (u - delta)/tau).
Discretisation: exact zero-order hold via scipy.linalg.expm of the block matrix [[A, B], [0, 0]]*h
(Van Loan). Riccati: scipy.linalg.solve_discrete_are. Gain K = (R + B'XB)^-1 B'XA.

Two sets of cases:
- "cases": 4- and 5-state gains for two vehicles, two periods, five speeds (q_steer = 0);
- "actuator_cases": the 5-state (actuator-augmented) design the controller uses by default, for
  all four sttrack presets, the four control periods of the README (0.01, 0.02, 0.05, 0.1 s),
  six speeds 1..45 m/s and two steering-state weights q_steer (0 = sttrack's default, 1), each
  with the discrete model (phi, gamma, row-major), the gain and the closed-loop spectral
  radius of phi - gamma K.

How the committed JSON was produced (scipy 1.17.1, numpy 2.4.6):
    python3 -m venv .venv && .venv/bin/pip install scipy numpy
    .venv/bin/python crates/sttrack/tests/reference/lqr_gains.py \
        > crates/sttrack/tests/reference/lqr_gains.json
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
# CommonRoad vehicle 2 (BMW 320i), `parameters_vehicle2`: axle cornering stiffness from the
# normalised C_S = 20.89 1/rad, mu = 1.048 and the static axle loads; default car's actuators.
_G = 9.80665
_M2, _LF2, _LR2, _MU2, _CS2 = 1093.0, 1.156, 1.422, 1.048, 20.89
VEHICLES["bmw320i"] = dict(m=_M2, iz=1791.0, lf=_LF2, lr=_LR2,
                           cf=_MU2 * _CS2 * _M2 * _G * _LR2 / (_LF2 + _LR2),
                           cr=_MU2 * _CS2 * _M2 * _G * _LF2 / (_LF2 + _LR2), tau=0.2)
# the default car with a 10 ms steering lag (sttrack `ideal`)
VEHICLES["ideal"] = dict(VEHICLES["default"], tau=0.01)
Q = [1.0, 0.0, 1.0, 0.0]
Q_STEER = 0.0
R = 10.0
SPEEDS = [1.0, 5.0, 10.0, 20.0, 30.0]
PERIODS = [0.01, 0.1]
ACT_VEHICLES = ["default", "bmw320i", "lincoln-mkz", "ideal"]
ACT_SPEEDS = [1.0, 5.0, 10.0, 20.0, 30.0, 45.0]
ACT_PERIODS = [0.01, 0.02, 0.05, 0.1]
ACT_Q_STEER = [0.0, 1.0]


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


def lqr(ad, bd, q, r):
    x = solve_discrete_are(ad, bd, q, r)
    k = np.linalg.solve(r + bd.T @ x @ bd, bd.T @ x @ ad)
    radius = max(abs(np.linalg.eigvals(ad - bd @ k)))
    return k, radius


def actuator_cases():
    cases = []
    for name in ACT_VEHICLES:
        p = VEHICLES[name]
        for h in ACT_PERIODS:
            for v in ACT_SPEEDS:
                for qs in ACT_Q_STEER:
                    a, b = augmented(p, v)
                    ad, bd = zoh(a, b, h)
                    k, radius = lqr(ad, bd, np.diag(Q + [qs]), np.array([[R]]))
                    cases.append({
                        "vehicle": name, "dt": h, "v": v, "q_steer": qs,
                        "k": [float(z) for z in k.ravel()],
                        "closed_loop_radius": float(radius),
                        "phi": [float(z) for z in ad.ravel()],
                        "gamma": [float(z) for z in bd.ravel()],
                    })
    return cases


def main():
    out = {"scipy": scipy.__version__, "numpy": np.__version__, "q": Q, "q_steer": Q_STEER,
           "r": R, "cases": []}
    for name in ["default", "lincoln-mkz"]:
        p = VEHICLES[name]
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
    out["actuator_cases"] = actuator_cases()
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
