# A recorded sequence: multi-page TIFF, folder of images, or a video file (OpenCV), with an
# optional truth CSV (frame, particle, x, y in px, frames from 1). Recorded frames are tracked as
# they are (noise=none); noise=paper_26db adds noise to them, a choice the run's notes and run.json record.
#   workbench experiment=tracking_compare dataset=tiff_sequence dataset.path=run.tif dataset.truth=truth.csv
# 12-bit data in 16-bit files: dataset.bit_depth=12 (default: the file's OME SignificantBits, else the
# type's own range); the detector's Canny thresholds are 8-bit levels of that scale.
# Calibration and frame interval: dataset.pixel_um_x/y (um/px) and dataset.dt_s (s), else the file's
# (OME PhysicalSizeX/Y, TimeIncrement or DeltaT; ImageJ resolution, unit, finterval; Micro-Manager
# PixelSize_um, Interval_ms; a video's frame rate), else none: tracks, drift and MSD stay in px and
# frames, and the run says which options give um and s. A tracker whose search radius (px per frame)
# cannot follow the motion gets a warning: the motion is measured on the recording's detections, or
# dataset.drift_mm_s (mm/s; needs the calibration and the interval) when given (0 checks nothing).
defaults:
  - /schema/dataset/tiff_sequence@_here_
  - override /noise@_global_.noise: none
  - _self_
