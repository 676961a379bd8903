# Baseline: pymoo's particle swarm (adaptive inertia and weights), pymoo's defaults written out.
defaults:
  - baseline_schema
  - _self_

plugin: pymoo_pso
name: pso
options:
  w: 0.9
  c1: 2.0
  c2: 2.0
  adaptive: true
  initial_velocity: random
  max_velocity_rate: 0.2
  pertube_best: true
