# No added noise: for recorded data, which carries its own.
defaults:
  - /schema/noise@_here_
  - _self_
kind: none
