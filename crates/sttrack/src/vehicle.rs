//! Vehicle models: kinematic and dynamic single-track models with actuator dynamics.
