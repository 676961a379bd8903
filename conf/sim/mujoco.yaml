# MuJoCo simulator (plugins/mujoco): the same robot, servo law and episode rules as sim=drake,
# on top of the schema the plugin registers as sim/mujoco_schema (MujocoSimConfig).
# The measurements behind these values are in docs/mujoco.md.
defaults:
  - mujoco_schema
  - _self_

plugin: mujoco
time_step: 0.002            # s; faithful against 0.5 ms (docs/mujoco.md)
solref_timeconst: 0.005     # s; MuJoCo's default 0.02 falls
solref_dampratio: 1.0
cone: elliptic              # elliptic | pyramidal
integrator: implicitfast    # implicitfast | implicit | euler
max_seconds: 15.0
friction: 1.0
goal_distance: 1.70         # m, the paper's sprint distance
fall_height: 0.20           # m, torso origin (walk-ready: 0.317 m)
fall_tilt_deg: 45.0
kp: 20.0                    # N·m/rad
kd: 0.5                     # N·m·s/rad
effort_limit: 2.5           # N·m, MX-28 stall torque at 12 V
velocity_limit: 5.76        # rad/s, MX-28 no-load speed at 12 V
armature: 0.0033            # kg·m², reflected rotor inertia per leg servo (estimate)
mass_scale: 0.932476        # 2.9 kg quoted / 3.11 kg in the source URDF
start_posture: first_knot   # first_knot | walk_ready
path_rate: 4.0              # base path samples per second
final_time_step: 0.002      # s; the true value (final.*) is scored at this step, null: off
final_top_k: 1              # how many of the best distinct gaits get one
