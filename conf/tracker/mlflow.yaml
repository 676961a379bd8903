defaults:
  - mlflow_schema
  - _self_

plugin: mlflow
# null: $MLFLOW_TRACKING_URI if set, else sqlite:///<launch directory>/mlflow.db
tracking_uri: null
experiment: gaitbench
