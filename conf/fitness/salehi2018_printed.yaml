defaults:
  - fitness_schema
  - _self_

plugin: salehi2018_printed
normaliser: 1.70
