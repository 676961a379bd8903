# Small perturbations: K = 2 worlds per evaluation with the ranges of the held-out worlds the
# true value is scored in (final.*: posture noise 0.006 rad, friction, kp and kd times
# [0.95, 1.05]), drawn from the run's own world stream, which never draws a held-out world
# (gaitbench.world.draw_worlds against held_out_worlds). Optimising over them rewards gaits
# that do not depend on one episode's numerical luck (docs/results/settings/).
samples: 2
aggregate: mean
cvar_share: 0.25
resample: run
friction: [0.95, 1.05]        # = sim.friction 1.0 times final.friction_scale
payload: [0.0, 0.0]
mass_scale: [1.0, 1.0]
kp_scale: [0.95, 1.05]        # = final.kp_scale
kd_scale: [0.95, 1.05]        # = final.kd_scale
effort_scale: [1.0, 1.0]
push_lateral: [0.0, 0.0]
push_frontal: [0.0, 0.0]
push_seconds: 0.1
push_time: [1.0, 3.0]
slope_deg: [0.0, 0.0]
posture_noise: 0.006          # = final.posture_noise
