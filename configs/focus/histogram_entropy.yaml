# A single focus measure: histogram_entropy.
defaults:
  - /schema/focus@_here_
  - _self_
name: histogram_entropy
measures: [histogram_entropy]
