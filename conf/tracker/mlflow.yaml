defaults:
  - mlflow_schema
  - _self_

plugin: mlflow
# null: $MLFLOW_TRACKING_URI if set, else sqlite:///<launch directory>/mlflow.db
tracking_uri: null
experiment: gaitbench
# Replay the best individual at the end of every run and log it under replay/ (sim=drake only)
log_replay: true
