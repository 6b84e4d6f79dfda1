# A single focus measure: m3.
defaults:
  - /schema/focus@_here_
  - _self_
name: m3
measures: [m3]
