# PCSS (Ruan & Zhao 2005; Eqs. 10-11): eps_r 5 px, eps_theta 5 deg, rho 0.7, S/M normalisation;
# unresolved particles go to the nearest free detection around the flow-predicted position.
defaults:
  - /schema/tracker@_here_
  - _self_
kind: pcss
