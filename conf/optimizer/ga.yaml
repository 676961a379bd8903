# Baseline: pymoo's GA with its defaults (tournament selection, SBX, polynomial mutation,
# fitness survival, duplicate elimination), started from the shared initial population.
defaults:
  - baseline_schema
  - _self_

plugin: pymoo_ga
name: ga
options: {}
