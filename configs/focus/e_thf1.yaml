# A single focus measure: e_thf1.
defaults:
  - /schema/focus@_here_
  - _self_
name: e_thf1
measures: [e_thf1]
