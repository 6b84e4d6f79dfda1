# A recorded focus stack: a multi-page TIFF or a folder of images.
#   workbench dataset=tiff_stack dataset.path=/data/stack.tif dataset.z_step_um=22.2
# The stack is scored as it is (noise=none); noise=paper_26db adds the paper's noise to it, a choice
# the run's notes and run.json (recorded_noise) record.
# 12-bit data in 16-bit files: dataset.bit_depth=12 (default: the file's OME SignificantBits, else the
# type's own range). More axes than Z (OME-TIFF, ImageJ): dataset.select={C:1}.
defaults:
  - /schema/dataset/tiff_stack@_here_
  - override /noise@_global_.noise: none
  - _self_
