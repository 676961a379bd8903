# Baseline: pymoo's CMA-ES. The first generation is the shared initial population and x0 its
# best member; sigma is in bound-normalised units (0.1 = a tenth of each gene's bound width).
defaults:
  - baseline_schema
  - _self_

plugin: pymoo_cmaes
name: cmaes
options:
  sigma: 0.1
  normalize: true
  restarts: 0
