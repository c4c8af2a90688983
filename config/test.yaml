# Tiny config for the workflow tests: the whole chain with seconds of DEM. Not physics.
sweep:
  - size_ratios: [1.5]
    initial: [lnb, mixed]
    f_large: [0.5]
    angles_deg: [25.0]
scene:
  flow: {height: 30.0}
resources:
  dem_ranks: 1
