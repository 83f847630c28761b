#!/usr/bin/env python3
"""CommonRoad's single-track model (`vehicle_dynamics_st`, package commonroad-vehicle-models
3.0.2, BSD-3) on its BMW 320i parameters (`parameters_vehicle2`), integrated by scipy's
solve_ivp (RK45, rtol 1e-10) — an integration independent of sttrack's plant, run live by
crates/sttrack/tests/commonroad_models.rs.

Usage: commonroad_st.py V0 DELTA ACCEL SECONDS
Holds the steering angle DELTA (rad, steering velocity 0) and the longitudinal acceleration
ACCEL (m/s^2) from straight driving at V0 (m/s) and prints one JSON object: the parameters
the Rust side builds its vehicle from, and the state every 0.1 s (t, x, y, yaw, v, yaw_rate,
beta).
"""
import json
import sys

import numpy as np
from scipy.integrate import solve_ivp
from vehiclemodels.parameters_vehicle2 import parameters_vehicle2
from vehiclemodels.vehicle_dynamics_st import vehicle_dynamics_st


def main():
    v0, delta, accel, seconds = (float(a) for a in sys.argv[1:5])
    p = parameters_vehicle2()
    x0 = [0.0, 0.0, delta, v0, 0.0, 0.0, 0.0]
    ts = np.round(np.arange(0.0, seconds + 1e-9, 0.1), 10)
    sol = solve_ivp(
        lambda t, x: vehicle_dynamics_st(x, [0.0, accel], p),
        (0.0, seconds),
        x0,
        method="RK45",
        rtol=1e-10,
        atol=1e-10,
        t_eval=ts,
    )
    assert sol.success, sol.message
    states = [
        dict(t=t, x=x[0], y=x[1], yaw=x[4], v=x[3], yaw_rate=x[5], beta=x[6])
        for t, x in zip(sol.t.tolist(), sol.y.T.tolist())
    ]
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
