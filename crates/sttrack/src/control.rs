//! Controllers: LQR lateral, dual-PID longitudinal, the lead–lag acceleration compensation and baselines.
