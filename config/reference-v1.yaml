# The first reference campaign (v1), shipped in data/v1/: the paper's 11 scenes (r = 1.25, 1.5, 2
# from LNB, SNB and mixed at f_L = 0.5; r = 1.25 from LNB at f_L = 0.25 and 0.75; 25 deg) in a
# 10 d x 10 d x 15 d box, with a protocol that is not the paper's: settled to KE < 1e-5 m g d, the
# flow started with a velocity ramp at the tilt (dem.start: ramp, 1 sqrt(g d) at the surface),
# one seed per LNB and SNB start, 3 seeds per mixed start. config/reference.yaml is its successor
# (the paper's protocol, 3 seeds everywhere). Read it with
#   pysegregate.data.load("<scene id>", pysegregate.data.campaign_directory("v1"))
# Rebuild it from its dumps: snakemake ship_data --configfile config/reference-v1.yaml
# (writes to data_dir). Keys: config/schema/config.schema.yaml.
sweep: r = 2, then 1.5, then the rest of
# r = 1.25 (the slowest), after the three r = 1.25 scenes that ran first.
sweep:
  - size_ratios: [1.25]
    initial: [lnb, snb]
    f_large: [0.5]
    angles_deg: [25.0]
    scene: &first {dem: {run_time: 4000.0, contact: {model: granular}}}
  - size_ratios: [1.25]
    initial: [lnb]
    f_large: [0.75]
    angles_deg: [25.0]
    scene: *first
  - size_ratios: [2.0]
    initial: [lnb, snb]
    f_large: [0.5]
    angles_deg: [25.0]
    scene: &fast {dem: {run_time: 1200.0}}
  - size_ratios: [2.0]
    initial: [mixed]
    f_large: [0.5]
    angles_deg: [25.0]
    seeds: [1, 2, 3]
    scene: *fast
  - size_ratios: [1.5]
    initial: [lnb]
    f_large: [0.5]
    angles_deg: [25.0]
    scene: &medium {dem: {run_time: 2000.0}}
  - size_ratios: [1.5]
    initial: [snb]
    f_large: [0.5]
    angles_deg: [25.0]
    scene: {dem: {run_time: 3000.0}}   # at 2000 not steady: y_com_L fell by 0.13 d between the last two quarters
  - size_ratios: [1.5]
    initial: [mixed]
    f_large: [0.5]
    angles_deg: [25.0]
    seeds: [1, 2, 3]
    scene: *medium
  - size_ratios: [1.25]
    initial: [mixed]
    f_large: [0.5]
    angles_deg: [25.0]
    seeds: [1, 2, 3]
    scene: {dem: {run_time: 3000.0}}
  - size_ratios: [1.25]
    initial: [lnb]
    f_large: [0.25]
    angles_deg: [25.0]
    scene: {dem: {run_time: 6000.0}}   # at 4000 not steady: y_com_L rose by 0.58 d between the last two quarters

scene:
  flow: {height: 15.0}          # also the DEM's target layer height (dem.layer_height: null)
  dem:
    box: {x: 10.0, y: 10.0}
    contact: {kn: 20000.0}
    dt: 5.0e-4
    settle: {max_time: 300.0, ke_threshold: 1.0e-5}
    dump_interval: 10.0
    checkpoint_interval: 100.0
    progress_interval: 50.0
    stress: true                # mu = tau/P and I from the DEM's own stresses

analysis:
  calibrate: {target: y_com}

data_dir: data/v1

resources:
  dem_ranks: 1                  # two DEM runs at once on two cores
