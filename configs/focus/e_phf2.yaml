# A single focus measure: e_phf2.
defaults:
  - /schema/focus@_here_
  - _self_
name: e_phf2
measures: [e_phf2]
