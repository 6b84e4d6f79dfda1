# A recorded sequence: multi-page TIFF, folder of images, or a video file (OpenCV), with an
# optional truth CSV (frame, particle, x, y in px, frames from 1). Recorded frames are tracked as
# they are: the noise group applies to generated sequences only.
#   workbench experiment=tracking_compare dataset=tiff_sequence dataset.path=run.tif dataset.truth=truth.csv
# 12-bit data in 16-bit files: dataset.bit_depth=12 (default: the file's OME SignificantBits, else the
# type's own range); the detector's Canny thresholds are 8-bit levels of that scale.
defaults:
  - tiff_sequence_schema
  - _self_
