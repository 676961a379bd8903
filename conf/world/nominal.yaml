# The nominal world: one episode per evaluation in the world as sim.* builds it, exactly the
# episodes of a run before worlds existed (docs/worlds.md).
samples: 1
aggregate: mean
cvar_share: 0.25
resample: run
friction: null
payload: [0.0, 0.0]
mass_scale: [1.0, 1.0]
kp_scale: [1.0, 1.0]
kd_scale: [1.0, 1.0]
effort_scale: [1.0, 1.0]
push_lateral: [0.0, 0.0]
push_frontal: [0.0, 0.0]
push_seconds: 0.1
push_time: [1.0, 3.0]
slope_deg: [0.0, 0.0]
posture_noise: 0.0
