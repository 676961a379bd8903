# The paper's model read literally: polynomials in raw step time (s), Fourier frequencies
# free in [0, literal_b_max x 2 pi / step_seconds], phases free. Its own fit of the same
# reference walk; the landscape around it is a cliff (docs/gait-model.md, benchmarks/landscape.py).
defaults:
  - poly_tfs
  - _self_

parameterisation: literal
