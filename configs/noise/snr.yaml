# Noise at a target SNR (Eq. 8), the variance set per frame from its image power.
#   workbench noise=snr noise.snr_db=20
defaults:
  - /schema/noise@_here_
  - _self_
kind: snr
snr_db: 26.0
