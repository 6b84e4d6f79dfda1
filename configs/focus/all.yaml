# Every focus measure of the library: the paper's eleven (Section 3.2), Pertuz et al. 2013's
# 28 operators and Royer et al. 2016's normalised DCT and Haar entropies (41 in all).
#   workbench experiment=focus_compare focus=all
defaults:
  - /schema/focus@_here_
  - _self_
name: all
measures:
  - e_thf1
  - e_phf2
  - normalized_variance
  - histogram_entropy
  - energy_laplacian
  - tenenbaum
  - smd
  - m_w
  - m1
  - m2
  - m3
  - acmo
  - bren
  - cont
  - curv
  - dcte
  - dctr
  - gder
  - glva
  - gllv
  - glvn
  - grae
  - grat
  - gras
  - helm
  - hise
  - hisr
  - lape
  - lapm
  - lapv
  - lapd
  - sfil
  - sfrq
  - teng
  - tenv
  - vola
  - wavs
  - wavv
  - wavr
  - dcts
  - haar_entropy
