"""The plant: JSBSim and MuJoCo in lockstep, one rigid-body integrator for the whole robot."""
