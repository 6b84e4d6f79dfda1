# @package _global_
# Trackers x sequences (Section 4): nearest neighbour, PCSS, enhanced PCSS, Shindler-style PCSS and
# trackpy with and without its drift predictor and laptrack (LAP linking), scored by Chenouard et al. 2014 (eps = 5 px).
#   workbench experiment=tracking_compare
#   workbench experiment=tracking_compare experiment.only=[pcss,enhanced_pcss] experiment.only_sequences=[paper_drift]
defaults:
  - /schema/experiment/tracking_compare@experiment
  - /tracker@experiment.trackers.nearest: nearest
  - /tracker@experiment.trackers.pcss: pcss
  - /tracker@experiment.trackers.enhanced_pcss: enhanced_pcss
  - /tracker@experiment.trackers.pcss_knn: pcss_knn
  - /tracker@experiment.trackers.trackpy: trackpy
  - /tracker@experiment.trackers.trackpy_drift: trackpy_drift
  - /tracker@experiment.trackers.laptrack: laptrack
  - override /dataset: synth_sequence
  - _self_

experiment:
  name: tracking_compare
  # Each sequence overrides the dataset (a synth_sequence, 30 frames, 25 beads per field, 0.6 mm/s,
  # 0.5 px jitter, the noise group's 26 dB). Keys of the experiment's own: sweep (the figures it
  # joins), snr_db (target SNR instead of the noise group), drop_detections (fraction of detections
  # removed at random: a detector that misses beads). Add one from the command line with
  #   '+experiment.sequences.fast_dense={drift_mm_s: 1.0, n_beads: 60}'
  sequences:
    paper_drift_sparse: {n_beads: 12, sweep: [density]}
    paper_drift: {sweep: [density, drift]}
    paper_drift_dense: {n_beads: 60, sweep: [density]}
    drift_0p2: {drift_mm_s: 0.2, sweep: [drift]}
    drift_1p0: {drift_mm_s: 1.0, sweep: [drift]}
    drift_1p5: {drift_mm_s: 1.5, sweep: [drift]}
    jitter_2px: {jitter_px: 2.0}
    rotation: {rotation_deg_per_frame: 2.0}  # drifting at 0.6 mm/s and turning 2 deg per frame
    shear: {shear_per_frame: 0.05}  # drifting, with x speed growing 0.05 px/frame per px of y
    adhesion: {n_beads: 15, n_pairs: 4, n_clusters: 2}  # per field: 15 single, 4 pairs, 2 triplets
    snr_16db: {snr_db: 16.0}
    snr_10db: {snr_db: 10.0}
    tips: {with_tips: true}
    missed_10pct: {drop_detections: 0.1}
