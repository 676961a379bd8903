# The paper's joint-trajectory model (plugins/poly_tfs): Eq. 1 polynomials for the support
# leg's pitch joints, Eq. 2 truncated Fourier series for the rest. Values on top of the schema
# the plugin registers as gait/poly_tfs_schema (PolyTfsConfig). docs/gait-model.md explains
# every gene, the parameterisations and the bounds.
defaults:
  - poly_tfs_schema
  - _self_

plugin: poly_tfs
step_seconds: 0.48            # s per step; a cycle is two mirrored steps
parameterisation: conditioned # conditioned (centred time, B in bands) | literal
poly_degree: 4                # 3 polynomials x 5 coefficients = 15 genes
tfs_terms: 3                  # 8 equations x 3 terms x (A, B, C) = 72 genes
share_yaw: true               # one hip-yaw equation for both legs
share_frontal: false          # separate hip/ankle roll equations for support and swing
bounds:
  poly: 0.10                  # rad, half-width around the reference
  A: 0.10                     # rad
  C: 0.30                     # rad (conditioned)
  literal_b_max: 2.0          # literal: B in [0, 2 x 2 pi / step_seconds]
knot_seconds: 0.01            # trajectory knots (first-order hold in the simulator)
blend_seconds: 0.04           # C1 cross-fade at every step boundary
ramp_seconds: 0.0             # > 0: ramp in from walk-ready over this long; 0: start at knot 0
init:
  kind: around_reference      # around_reference | uniform
  sigma: 0.02                 # Gaussian noise, share of each gene's bound width
  include_reference: true     # row 0 of the initial population is the reference
reference: null               # path to a JSON with names/values; null: the shipped fit
