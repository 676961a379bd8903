# @package _global_
# The paper's fitness in a box twice as wide around the reference, so that gaits unlike the
# reference (and faster ones) are inside it; generation 1 has the paper problem's absolute
# spread (sigma 0.10 of the doubled width) (calibration: docs/problems.md).
defaults:
  - override /fitness: salehi2018_forward

problem:
  name: wide
  targets: [0.2, 0.4, 0.6, 0.8, 0.95]

budget:
  evaluations: 400

gait:
  bounds:
    poly: 0.20
    A: 0.20
    C: 0.60
  init:
    kind: around_reference
    sigma: 0.10
    include_reference: false
