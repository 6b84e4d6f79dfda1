# The paper's two entropies beside the energy of the same subbands (sum of c^2, without the
# entropy's -ln c^2 weight): what the entropy does to the width of a focus curve.
#   workbench experiment=focus_compare focus=ablation
defaults:
  - /schema/focus@_here_
  - _self_
name: ablation
measures: [e_thf1, thf1_energy, e_phf2, phf2_energy]
