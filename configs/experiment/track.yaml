# @package _global_
# One recording: detect (detector group, auto by default), link (the linker the measured motion
# calls for, or experiment.linker), then tracks.csv, motion.csv (drift, MSD exponent, D), emsd.csv.
#   workbench experiment=track dataset=tiff_sequence dataset.path=../shared/data/real/brightfield
#   workbench experiment=track dataset=tiff_sequence dataset.path=run.tif detector=spots experiment.detector.polarity=dark
defaults:
  - /schema/experiment/track@experiment
  - /detector: auto
  - override /dataset: tiff_sequence
  - _self_

experiment:
  name: track
