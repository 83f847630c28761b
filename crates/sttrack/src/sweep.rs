//! Parameter sweeps: grids, case enumeration, sharding and per-case seeds.
