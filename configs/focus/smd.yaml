# A single focus measure: smd.
defaults:
  - /schema/focus@_here_
  - _self_
name: smd
measures: [smd]
