defaults:
  - fitness_schema
  - _self_

plugin: salehi2018_forward
normaliser: 1.70
