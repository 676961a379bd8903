# @package _global_
# The benchmark suite (docs/problems.md): every problem x GA-1..GA-4, the null baseline,
# CMA-ES and DE x 15 paired seeds (seed = the problem's instance, shared by all optimisers).
#   python -m gaitbench --multirun experiment=suite                        # 4 x 7 x 15 = 420 jobs
#   python -m gaitbench --multirun experiment=suite problem=paper optimizer=ga1,ga2,ga3,ga4,resample
#   python -m gaitbench report <parent run id printed at the start>
# Jobs of one seed share their generation 1 (common random numbers): the report pairs them.
defaults:
  - override /optimizer: ga4

optimizer:
  pop_size: 20

tracker:
  experiment: suite

finish:
  replay: false

hydra:
  sweeper:
    params:
      problem: paper,uniform,wide,speed
      optimizer: ga1,ga2,ga3,ga4,resample,cmaes,de
      seed: range(0,15)
