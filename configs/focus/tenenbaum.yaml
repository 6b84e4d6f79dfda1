# A single focus measure: tenenbaum.
defaults:
  - /schema/focus@_here_
  - _self_
name: tenenbaum
measures: [tenenbaum]
