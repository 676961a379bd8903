# GA-1 (Salehi et al. 2018, Table 2): parents chosen at random, random-parts crossover,
# 10 % single-gene mutation, children replace their parents. `random_pairs` draws every pair
# independently, as the paper says; `selection: random` is pymoo's permutation, which uses each
# parent once and so only reshuffles the genes (docs/optimizers.md).
defaults:
  - genetic_schema
  - _self_

name: ga1
selection: random_pairs
crossover:
  name: random_parts
  prob: 1.0
  swap_prob: 0.5
survival: generational
mutation:
  rate: 0.1
  draw: uniform
eliminate_duplicates: none
