# A single focus measure: normalized_variance.
defaults:
  - /schema/focus@_here_
  - _self_
name: normalized_variance
measures: [normalized_variance]
