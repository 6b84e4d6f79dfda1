# The paper's eleven focus measures (Section 3.2), Haar wavelet.
defaults:
  - /schema/focus@_here_
  - _self_
name: paper
