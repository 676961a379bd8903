# @package _global_
# The paper's protocol with the goal out of reach: every episode runs its full 15 s, and the
# `speed` fitness (forward-signed Eq. 3 over the whole episode, + 1 for not falling) ranks the
# walkers by how far, i.e. how fast, they go. The report adds each optimiser's best speed.
#   python -m gaitbench --multirun experiment=speed
# Same spread and sweep as experiment=salehi2018 (docs/report.md, "Presets").
defaults:
  - override /sim: drake
  - override /fitness: speed
  - override /optimizer: ga4

sim:
  goal_distance: 100.0

optimizer:
  pop_size: 20

# The narrow box of the paper's protocol, unlike problem=speed (which walks in the wide one).
problem:
  name: speed_narrow
  targets: [1.5, 2.0, 2.25, 2.5, 2.75]

budget:
  evaluations: 200

gait:
  init:
    kind: around_reference
    sigma: 0.20
    include_reference: false

hydra:
  sweeper:
    params:
      optimizer: ga1,ga2,ga3,ga4
      seed: 0,1,2,3,4
