# Embedded default: runs end to end on a 2-core laptop (see README). Placeholder until tuned.
sweep:
  - size_ratios: [2.0]
    initial: [lnb, snb, mixed]
    f_large: [0.5]
    angles_deg: [25.0]
scene:
  flow: {height: 30.0}
resources:
  dem_ranks: 1
