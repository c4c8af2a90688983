# The default workflow config: `snakemake --cores 2` runs it end to end on a 2-core machine in
# minutes (time and numbers: docs/performance.md#quick-start). Keys: config/schema/config.schema.yaml.
# Five scenes at f_L = 0.5, 25 deg: r = 2 from LNB, SNB and mixed starts, r = 1.25 (three times
# slower) from LNB and mixed, each start held out by the others of its size ratio. Traded for
# speed against the paper's system (config/paper.yaml; docs/dem.md, small systems): an 8 d x 8 d
# base and a 10 d layer, contacts 40 times softer (kn = 5e3 m g/d, dt = 1.5e-3 sqrt(d/g)), a
# looser settling criterion (1e-5 m g d) and a velocity ramp at the tilt, no stresses in the dumps.
sweep:
  - size_ratios: [2.0]
    initial: [lnb, snb, mixed]
    f_large: [0.5]
    angles_deg: [25.0]
  - size_ratios: [1.25]
    initial: [lnb, mixed]
    f_large: [0.5]
    angles_deg: [25.0]
    scene: {dem: {run_time: 1500.0}}   # r = 1.25 segregates about 3x slower than r = 2

scene:
  flow: {height: 10.0}          # also the DEM's target layer height (dem.layer_height: null)
  dem:
    box: {x: 8.0, y: 8.0}
    contact: {model: hooke_pairwise, kn: 5000.0}
    dt: 1.5e-3
    settle: {max_time: 200.0, ke_threshold: 1.0e-5}
    run_time: 600.0
    dump_interval: 10.0
    checkpoint_interval: 100.0
    progress_interval: 50.0

resources:
  dem_ranks: 1                  # two DEM scenes run at once on two cores

analysis:
  # The SNB start moves y_com_L by only ~0.3 d, so y_com(t) alone leaves alpha0 and b undetermined
  # for it (relative standard error 51 % at r = 2, correlation +0.99 with b); the bulk profiles
  # added by `both` determine them (alpha0 = 0.25 +- 0.07, b = 0.054 +- 0.013).
  calibrate: {target: both}
