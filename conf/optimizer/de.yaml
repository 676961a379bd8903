# Baseline: pymoo's differential evolution, pymoo's defaults written out.
defaults:
  - baseline_schema
  - _self_

plugin: pymoo_de
name: de
options:
  variant: DE/best/1/bin
  F: 0.5
  CR: 0.2
