# Enhanced PCSS (Section 4.2, Figure 10): PCSS, and below rho a coarse-to-fine ZNCC template
# search (Eqs. 12-13) around the predicted position, with the refined Hough centre as position.
defaults:
  - /schema/tracker@_here_
  - _self_
kind: enhanced_pcss
