# A single focus measure: energy_laplacian.
defaults:
  - /schema/focus@_here_
  - _self_
name: energy_laplacian
measures: [energy_laplacian]
