# @package _global_
# "The initial population is created randomly" (the paper, Section 3.3): generation 1 uniform
# in the paper's box, Eq. 3 forward, 170 cm goal (calibration: docs/problems.md).
defaults:
  - override /fitness: salehi2018_forward

problem:
  name: uniform
  targets: [0.2, 0.4, 0.6, 0.8, 0.95]

budget:
  evaluations: 400

gait:
  init:
    kind: uniform
