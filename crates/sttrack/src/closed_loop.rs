//! The closed-loop runner: the one place where a vehicle model and a controller are stepped together.
