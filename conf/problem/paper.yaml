# @package _global_
# The paper's protocol (Salehi et al. 2018, Section 4): Eq. 3 forward, 170 cm goal, 20 x 10
# evaluations, generation 1 drawn around the reference walk with sigma = 0.20 of each gene's
# bound width and without the reference itself, so that it does not yet walk
# (calibration: docs/problems.md).
defaults:
  - override /fitness: salehi2018_forward

problem:
  name: paper
  targets: [0.2, 0.4, 0.6, 0.8, 0.95]

budget:
  evaluations: 200

gait:
  init:
    kind: around_reference
    sigma: 0.20
    include_reference: false
