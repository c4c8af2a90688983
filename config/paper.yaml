# The paper's 11 scenes at full size, for a cluster (Kumawat & Tripathi: base 20 d x 20 d, settled
# layer H ~ 30 d, theta = 25 deg, e = 0.88, friction 0.5; settled to KE < 1e-6 m g d and tilted
# from rest; kn = 2e5 m g/d and dt = 1e-4 sqrt(d/g), which the paper does not state):
#   snakemake --profile profiles/slurm --configfile config/paper.yaml
# Cost per scene and campaign: docs/performance.md#costs; ranks, account, resuming: docs/workflow.md.
# r = 1.25 segregates slowly: if y_com_L has not levelled off by t = 4000, raise dem.run_time
# and run again; each DEM run continues from its newest checkpoint.
sweep:
  # r = 1.25, 1.5, 2 from each initial configuration at equal composition (paper figs. 1, 3, 4)
  - size_ratios: [1.25, 1.5]
    initial: [lnb, snb, mixed]
    f_large: [0.5]
    angles_deg: [25.0]
  - size_ratios: [2.0]
    initial: [lnb]
    f_large: [0.5]
    angles_deg: [25.0]
  # r = 2 SNB and mixed beds can stay jammed when tilted from rest (in the reference box,
  # benchmarks/start_from_rest.py): the smallest ramp that started every one of them there
  - size_ratios: [2.0]
    initial: [snb, mixed]
    f_large: [0.5]
    angles_deg: [25.0]
    scene: {dem: {start: {method: ramp, surface_velocity: 0.25}}}
  # r = 1.25, small-rich and large-rich mixtures from LNB (paper fig. 2)
  - size_ratios: [1.25]
    initial: [lnb]
    f_large: [0.25, 0.75]
    angles_deg: [25.0]

scene:
  flow: {height: 30.0}          # the DEM's target layer height (dem.layer_height: null)
  dem:
    box: {x: 20.0, y: 20.0}
    start: {method: rest}
    run_time: 4000.0
    dump_interval: 5.0
    stress: true                # stresses in the dumps: mu(I) and I from the DEM for calibration

resources:
  dem_ranks: 8                  # local runs; profiles/slurm sets 16 per DEM job
