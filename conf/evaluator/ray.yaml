defaults:
  - evaluator_schema
  - _self_

plugin: ray
# null: start a local Ray; auto or ray://HOST:10001: join an existing cluster.
address: null
# 0: one actor per CPU the cluster offers, divided by the jobs a joblib launcher runs at once.
workers: 0
