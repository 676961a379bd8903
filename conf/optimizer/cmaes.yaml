# Baseline: pymoo's CMA-ES. The first generation is the shared initial population; x0 and sigma
# are its mean and spread (bound-normalised units), so it starts from the problem's initial
# distribution (docs/optimizers.md, "Priors"), not from the best member.
defaults:
  - baseline_schema
  - _self_

plugin: pymoo_cmaes
name: cmaes
options:
  normalize: true
  restarts: 0
