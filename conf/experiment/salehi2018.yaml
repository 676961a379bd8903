# @package _global_
# The paper's protocol (Salehi et al. 2018, Section 4 and Table 3): GA-1..GA-4, 20 chromosomes
# x 10 generations, five repetitions (seeds 0-4), forward-signed Eq. 3 on the Drake robot.
#   python -m gaitbench --multirun experiment=salehi2018                  # 4 x 5 = 20 jobs
#   python -m gaitbench --multirun experiment=salehi2018 optimizer=ga1,ga2,ga3,ga4,cmaes,de,random
#   python -m gaitbench report <parent run id printed at the start>
# The initial spread and why: docs/report.md ("Presets").
defaults:
  - override /sim: drake
  - override /fitness: salehi2018_forward
  - override /optimizer: ga4

optimizer:
  pop_size: 20
  generations: 10

gait:
  init:
    kind: around_reference
    # Gaussian noise, share of each gene's bound width: wide enough that most of generation 1
    # falls (Eq. 3 saturates near 1 at 170 cm, so a population of walkers leaves nothing to
    # optimise; at 0.10 every GA still ended near 1), narrow enough that a few still walk
    # (measured: docs/report.md, "Presets").
    sigma: 0.20
    # The reference itself walks to 170 cm: seeding it would put fitness ~1 in generation 1.
    include_reference: false

hydra:
  sweeper:
    params:
      optimizer: ga1,ga2,ga3,ga4
      seed: 0,1,2,3,4
