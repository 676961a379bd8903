# @package _global_
# Walk as fast and straight as possible for the whole episode (no goal stop), in the wide box.
# Fitness = Eq. 3 forward over 15 s / 1.70 m + 1 for staying up, so a survivor at v m/s scores
# about 1 + 15 v / 1.7: the targets are 0.06, 0.11, 0.14 (the reference), 0.17 and 0.20 m/s.
defaults:
  - override /fitness: speed

problem:
  name: speed
  targets: [1.5, 2.0, 2.25, 2.5, 2.75]

budget:
  evaluations: 400

sim:
  goal_distance: 100.0

gait:
  bounds:
    poly: 0.20
    A: 0.20
    C: 0.60
  init:
    kind: around_reference
    sigma: 0.10
    include_reference: false
