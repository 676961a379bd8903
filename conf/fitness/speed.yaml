defaults:
  - fitness_schema
  - _self_

plugin: speed
normaliser: 1.70
