//! Target trajectories: speed profiles on a reference path and their time parameterisation.
