# @package _global_
# The paper's protocol (Salehi et al. 2018, Section 4 and Table 3): GA-1..GA-4, 20 chromosomes
# x 10 generations, five repetitions (seeds 0-4), forward-signed Eq. 3 on the Drake robot.
#   python -m gaitbench --multirun experiment=salehi2018                  # 4 x 5 = 20 jobs
#   python -m gaitbench --multirun experiment=salehi2018 optimizer=ga1,ga2,ga3,ga4,cmaes,de,random
#   python -m gaitbench report <parent run id printed at the start>
# The initial spread and why: docs/report.md ("Presets").
# The problem (Eq. 3, 200 evaluations, generation 1 at sigma 0.20 without the reference) is
# conf/problem/paper.yaml; this preset adds the robot, the GAs' population and the sweep.
defaults:
  - override /sim: drake
  - override /problem: paper
  - override /optimizer: ga4

optimizer:
  pop_size: 20

hydra:
  sweeper:
    params:
      optimizer: ga1,ga2,ga3,ga4
      seed: 0,1,2,3,4
