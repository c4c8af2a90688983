# Reference DEM campaign: the paper's 11 scenes (Kumawat & Tripathi: r = 1.25, 1.5, 2 from LNB, SNB
# and mixed at f_L = 0.5, and r = 1.25 from LNB at f_L = 0.25 and 0.75; 25 deg) in the largest box
# this 2-core machine affords in about 3 hours of wall time on both cores, with 3 seeds of each
# mixed start to measure the seed-to-seed noise. Its reduced fields are shipped in data/ as each
# scene finishes (pysegregate.data.available() lists what is there). Keys: config/schema/config.schema.yaml.
#   PYTHONPATH=$PWD nohup nice -n 10 snakemake --cores 2 --configfile config/reference.yaml \
#       --keep-going > campaign.log 2>&1 &
# Interrupted? Run the same command again (after `snakemake --unlock --configfile
# config/reference.yaml` if the run was killed): finished scenes are kept, each DEM run resumes
# from its newest checkpoint (every 100 sqrt(d/g)). Once a scene's results/<id>/fields.nc exists,
# `snakemake --nolock --cores 1 --configfile config/reference.yaml data/<id>.nc` packs it into
# data/; `... ship_data` packs every scene whose DEM runs have finished, and with
# `--forcerun reduce` rebuilds data/ from the dumps with the current reduction code.
#
# Size (from the DEM speed study, docs/performance.md): base 10 d x 10 d, layer
# 15 d, kn = 2e4 m g/d, dt = 5e-4 sqrt(d/g) (31 steps per small-small contact; 0.22x the atom-steps
# of the paper's contact, bias about twice the seed noise of a 5 x 5 x 8 box after 40 sqrt(d/g)).
# About 1000 (r = 2) to 1550 (r = 1.25, f_L = 0.25) flowing grains + 79 base grains (measured:
# 831 small + 425 large at r = 1.25, f_L = 0.5, settled in 31.5 sqrt(d/g) to H = 14.3 d). Cost: 17
# runs, 1.1e11 atom-steps in all at run_time 4000 / 2000 / 1200 for r = 1.25 / 1.5 / 2. The
# first three r = 1.25 scenes (LNB and SNB at f_L = 0.5, LNB at 0.75) ran with `granular` at the
# measured 5.2e6 atom-steps per CPU second and keep it, so that they stay finished and resume from
# their checkpoints; the others run with the default `hooke_pairwise`, the same physics (docs/dem.md)
# at about 1.5x the speed at this size. r = 1.25 segregates slowest: from LNB its y_com_L rose
# from 3.6 to 10.0 d by t = 2000 and by 0.35 d more over the last quarter of a 3000 run, more than 5 %
# of its change (not steady), so its runs were raised to 4000 (continued from the checkpoints). The mixed start, which has less
# than half that distance to travel, runs 3000.
# Steady state (pysegregate.data.steady_state): the flow outcome is `flowing` and the mean y_com_L
# of the last quarter of the run differs from that of the quarter before by at most twice its
# standard error or 5 % of the total change; if a scene fails it, raise its run_time.
#
# Order: snakemake starts the DEM jobs in the order of the sweep: r = 2, then 1.5, then the rest of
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

resources:
  dem_ranks: 1                  # two DEM runs at once on two cores
