defaults:
  - evaluator_schema
  - _self_

plugin: serial
workers: 1
