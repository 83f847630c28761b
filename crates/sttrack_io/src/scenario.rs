//! Scenario files (TOML): road, speed profile, noise, vehicle and controller sections.
