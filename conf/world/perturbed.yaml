# What a real Darwin-OP meets, drawn per world (sources and reasoning: docs/worlds.md).
samples: 4
aggregate: mean
cvar_share: 0.25
resample: run
friction: [0.5, 1.0]          # rubber soles: carpet / lab floor (nominal 1.0)
payload: [0.0, 0.2]           # kg at the torso CoM: a spare battery or a sensor
mass_scale: [0.95, 1.05]      # link masses +-5 % (2.8-2.9 kg quoted vs 3.11 kg in the URDF)
kp_scale: [0.8, 1.2]          # MX-28 servo spread
kd_scale: [0.8, 1.2]
effort_scale: [0.92, 1.0]     # stall torque 2.5 N·m at 12 V down to 2.3 N·m at 11.1 V
push_lateral: [0.0, 0.3]      # N·s sideways on the torso: 0.1 m/s on 2.9 kg at most
push_frontal: [0.0, 0.3]      # N·s forwards or backwards
push_seconds: 0.1
push_time: [1.0, 3.0]         # s after the start
slope_deg: [0.0, 2.0]         # floor tilt, any direction
posture_noise: 0.006          # rad per start angle: the MX-28's 0.33 deg backlash
