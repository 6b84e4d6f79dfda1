# A single focus measure: m2.
defaults:
  - /schema/focus@_here_
  - _self_
name: m2
measures: [m2]
