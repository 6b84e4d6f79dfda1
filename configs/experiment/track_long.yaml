# @package _global_
# A recording longer than memory: read, detected and linked a chunk of frames at a time, in this
# process, on a process pool or on a Ray cluster; the chunks joined exactly (the one pass's tracks).
# Writes tracks.csv (streamed, by frame then particle), features.csv and run.json's throughput.
#   workbench experiment=track_long dataset.path=long.tif
#   workbench experiment=track_long dataset.path=long.tif experiment.backend=process experiment.workers=2
#   workbench experiment=track_long dataset.path=long.tif +tracker@experiment.tracker=trackpy
defaults:
  - /schema/experiment/track_long@experiment
  - /detector: auto
  - override /dataset: tiff_sequence
  - _self_

experiment:
  name: track_long
