#!/usr/bin/env python3
"""CommonRoad's vehicle models (package commonroad-vehicle-models 3.0.2, BSD-3) on one shared
input sequence, integrated by scipy (LSODA, rtol 1e-9, steps of at most 5 ms) — independent of
sttrack's plant, run live by crates/sttrack/tests/commonroad_models.rs.

Usage: commonroad_models.py MODEL V0 swing STEER_RATE
       commonroad_models.py MODEL V0 hold DELTA ACCEL SECONDS
MODEL is `ks` (kinematic single track), `st` (single track) or `mb` (multi-body, PAC2002
tyres) on the BMW 320i (`parameters_vehicle2`), from straight driving at V0 m/s.
`swing`: the steering velocity is +STEER_RATE rad/s for 1 s, 0 for 1 s, -2*STEER_RATE for
1 s, 0 for 1 s, +STEER_RATE for 1 s, then 0 (the angle rises to STEER_RATE rad, swings to
-STEER_RATE and returns to 0); the longitudinal acceleration is +1 m/s^2 for 3 s, then
-1 m/s^2, to 6 s. `hold`: the steering angle DELTA (rad) and the acceleration ACCEL (m/s^2)
held from the start for SECONDS. Prints one JSON object: the parameters, and every 0.01 s the
state at the
centre of gravity (t, x, y, yaw, yaw_rate, v, delta), which starts at the origin; the KS
model's rear-axle reference point is moved to the centre of gravity (x + b cos(yaw),
y + b sin(yaw)).
"""
import json
import math
import sys

import numpy as np
from scipy.integrate import solve_ivp
from vehiclemodels.init_mb import init_mb
from vehiclemodels.parameters_vehicle2 import parameters_vehicle2
from vehiclemodels.vehicle_dynamics_ks import vehicle_dynamics_ks
from vehiclemodels.vehicle_dynamics_mb import vehicle_dynamics_mb
from vehiclemodels.vehicle_dynamics_st import vehicle_dynamics_st

def sequence(argv):
    """(inputs(t) -> [steering velocity, acceleration], initial angle, seconds) of the sequence."""
    if argv[0] == "swing":
        rate = float(argv[1])
        phases = [(1.0, rate), (2.0, 0.0), (3.0, -2.0 * rate), (4.0, 0.0), (5.0, rate)]

        def swing(t):
            sv = next((r for end, r in phases if t < end), 0.0)
            return [sv, 1.0 if t < 3.0 else -1.0]

        return swing, 0.0, 6.0
    if argv[0] == "hold":
        delta, accel, seconds = (float(a) for a in argv[1:4])
        return (lambda t: [0.0, accel]), delta, seconds
    raise SystemExit(f"unknown sequence {argv[0]!r} (swing, hold)")


def main():
    model, v0 = sys.argv[1], float(sys.argv[2])
    inputs, delta0, seconds = sequence(sys.argv[3:])
    p = parameters_vehicle2()
    if model == "ks":
        # the rear axle b behind the origin: the centre of gravity starts at the origin
        x0, f = [-p.b, 0.0, delta0, v0, 0.0], vehicle_dynamics_ks
    elif model == "st":
        x0, f = [0.0, 0.0, delta0, v0, 0.0, 0.0, 0.0], vehicle_dynamics_st
    elif model == "mb":
        x0, f = init_mb([0.0, 0.0, delta0, v0, 0.0, 0.0, 0.0], p), vehicle_dynamics_mb
    else:
        raise SystemExit(f"unknown model {model!r} (ks, st, mb)")
    ts = np.round(np.arange(0.0, seconds + 1e-9, 0.01), 10)
    # the inputs switch at whole seconds: integrate each second on its own
    t_all, y_all, x = [], [], x0
    for k in range(int(round(seconds))):
        span = (float(k), float(k + 1))
        sol = solve_ivp(
            lambda t, s: f(s, inputs(t), p),
            span,
            x,
            method="LSODA",
            rtol=1e-9,
            atol=1e-9,
            max_step=0.005,
            t_eval=[t for t in ts if span[0] <= t <= span[1]],
        )
        assert sol.success, sol.message
        last = k + 1 == int(round(seconds))
        keep = len(sol.t) if last else len(sol.t) - 1
        t_all += sol.t.tolist()[:keep]
        y_all += sol.y.T.tolist()[:keep]
        x = sol.y[:, -1].tolist()
    states = []
    for t, s in zip(t_all, y_all):
        yaw = s[4]
        if model == "ks":
            cg = (s[0] + p.b * math.cos(yaw), s[1] + p.b * math.sin(yaw))
            r = s[3] / (p.a + p.b) * math.tan(s[2])
            v = s[3]
        elif model == "st":
            cg, r, v = (s[0], s[1]), s[5], s[3]
        else:
            cg, r, v = (s[0], s[1]), s[5], math.hypot(s[3], s[10])
        states.append(dict(t=t, x=cg[0], y=cg[1], yaw=yaw, yaw_rate=r, v=v, delta=s[2]))
    params = dict(
        m=p.m,
        i_z=p.I_z,
        lf=p.a,
        lr=p.b,
        h_cg=p.h_s,
        mu=p.tire.p_dy1,
        c_s=-p.tire.p_ky1 / p.tire.p_dy1,
        g=9.81,
    )
    json.dump(dict(params=params, states=states), sys.stdout)


if __name__ == "__main__":
    main()
