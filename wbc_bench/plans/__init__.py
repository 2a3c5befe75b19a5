"""Plans the envs publish and the controllers follow: setpoint trajectories (Table 6.2),
contact sequences and whole-body keyframes (thesis 9.1.2)."""
