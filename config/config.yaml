# The embedded default: `snakemake --cores 2` runs it end to end on a 2-core machine in under
# 15 minutes (measured for `pip install . && snakemake --cores 2`: 2 min 0 s on an idle 2-core
# machine, each DEM scene about 45 s on one core; 7 min 40 s while other jobs shared the machine). Keys:
# config/schema/config.schema.yaml.
#
# Three scenes, r = 2 from the three initial configurations, so that the DEM shows the paper's
# result in minutes. Measured y_com_L of the large grains (d above the base; end = mean over the
# last 10 % of the run): LNB 2.53 -> 7.19, mixed 4.73 -> 7.25, SNB 6.89 -> 7.21, i.e. rises of
# 4.7 d and 2.5 d from LNB and mixed and the same final state within 0.06 d. r = 2 segregates
# fastest of the paper's size ratios; r = 1.25 and the full box are in config/paper.yaml.
#
# Traded for speed, against the paper (config/paper.yaml):
#   box 8 d x 8 d instead of 20 d x 20 d (about 400 grains instead of ~9000): noisier profiles,
#     and only 44 large grains;
#   layer H = 10 d instead of 30 d: segregation over a third of the distance, and a larger share
#     of the layer sits in the base and surface regions where phi drops;
#   contacts 40 times softer (kn = 5e3 instead of 2e5 m g/d), which allows a 15 times longer time
#     step (dt = 1.5e-3, 21 steps per small-small contact): at 25 deg this shifts velocities and the
#     inertial number by roughly 10-20 % (docs: 10 % for kn 2e5 -> 2e4), the solids fraction and
#     tau/P much less;
#   600 sqrt(d/g) of flow (the LNB start has levelled off by t ~ 450) and a looser settling
#     criterion (kinetic energy 1e-5 instead of 1e-6 m g d per grain);
#   no stress in the dumps, so the calibration takes I from the velocity profile and the DEM's phi
#     (see the README, Calibration) rather than from the measured stresses.
sweep:
  - size_ratios: [2.0]
    initial: [lnb, snb, mixed]
    f_large: [0.5]
    angles_deg: [25.0]

scene:
  flow: {height: 10.0}          # also the DEM's target layer height (dem.layer_height: null)
  dem:
    box: {x: 8.0, y: 8.0}
    contact: {model: granular, kn: 5000.0}
    dt: 1.5e-3
    settle: {max_time: 200.0, ke_threshold: 1.0e-5}
    run_time: 600.0
    dump_interval: 10.0
    checkpoint_interval: 100.0
    progress_interval: 50.0

resources:
  dem_ranks: 1                  # two DEM scenes run at once on two cores
