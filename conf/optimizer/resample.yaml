# The null baseline: the shared initial population, then every generation pop_size new draws
# from the problem's initial distribution. No selection, no variation: an optimiser that does
# not beat it has learnt nothing from its evaluations.
defaults:
  - baseline_schema
  - _self_

plugin: resample
name: resample
options: {}
