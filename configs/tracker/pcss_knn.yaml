# Enhanced PCSS with Shindler et al. 2010's options: patterns of the k = 8 nearest neighbours and
# the position predicted from the track's last velocity.
defaults:
  - /schema/tracker@_here_
  - _self_
kind: enhanced_pcss
pattern:
  neighbours: knn
  k: 8
predict: track
