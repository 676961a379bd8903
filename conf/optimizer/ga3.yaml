# GA-3 (Salehi et al. 2018, Table 2): roulette-wheel parents, crossover swaps "all pitches
# and all rolls" (the sagittal or the frontal genes as one block), 10 % single-gene mutation,
# children replace their parents.
defaults:
  - genetic_schema
  - _self_

name: ga3
selection: roulette
crossover:
  name: plane_block
  prob: 1.0
survival: generational
mutation:
  rate: 0.1
  draw: uniform
eliminate_duplicates: none
