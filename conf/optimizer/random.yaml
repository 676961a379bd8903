# Baseline: pure random search. The shared initial population, then pop_size uniform samples
# within the gene bounds per generation.
defaults:
  - baseline_schema
  - _self_

plugin: random_search
name: random
options: {}
