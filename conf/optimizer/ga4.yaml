# GA-4 (Salehi et al. 2018, Table 2, "Hybrid"): roulette-wheel parents, random-parts
# crossover, 10 % single-gene mutation, then the best pop_size of parents + children survive.
# It fills with clones within a few generations: `optimizer.eliminate_duplicates=mutate`
# (or `pymoo`) is the variant that keeps every child new.
defaults:
  - genetic_schema
  - _self_

name: ga4
selection: roulette
crossover:
  name: random_parts
  prob: 1.0
  swap_prob: 0.5
survival: elitist
mutation:
  rate: 0.1
  draw: uniform
eliminate_duplicates: none
