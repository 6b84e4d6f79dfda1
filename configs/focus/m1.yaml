# A single focus measure: m1.
defaults:
  - /schema/focus@_here_
  - _self_
name: m1
measures: [m1]
