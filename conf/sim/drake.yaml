# Drake simulator (plugins/drake): values on top of the schema the plugin registers as
# sim/drake_schema (DrakeSimConfig), so Hydra type-checks every override.
# The measurements behind these defaults are in docs/simulator.md.
defaults:
  - drake_schema
  - _self_

plugin: drake
time_step: 0.008            # s; SAP, near_rigid_threshold 0 (docs/simulator.md)
contact_model: point        # point | hydroelastic
discrete_solver: sap
near_rigid_threshold: 0.0
servo_discretization: symplectic  # symplectic | backward_euler (docs/simulator.md)
servo: pd_constraint        # pd_constraint | spring_damper (docs/simulator.md)
integration_scheme: discrete  # discrete | cenic (docs/simulator.md)
point_contact_stiffness: null    # N/m, each foot sphere on the ground; null: Drake's 5e5
hunt_crossley_dissipation: null  # s/m; null: Drake's 50; CENIC only, SAP ignores it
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
final_time_step: 0.001      # s; the true value (final.*) is scored at this step, null: off
final_top_k: 1              # how many of the best distinct gaits get one
