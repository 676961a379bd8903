defaults:
  - evaluator_schema
  - _self_

plugin: process
# 0: one worker per core available to this process.
workers: 0
episode_timeout: 300.0
start_method: spawn
