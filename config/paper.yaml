# The paper's scenes at full size, for a cluster (Kumawat & Tripathi: base 20 d x 20 d, settled
# layer H ~ 30 d, theta = 25 deg, e = 0.88, friction 0.5; the DEM schema's defaults are these
# values, with kn = 2e5 m g/d and dt = 1e-4 sqrt(d/g), which the paper does not state).
#   snakemake --profile profiles/slurm --configfile config/paper.yaml
#
# Estimated cost per scene (from the DEM's measured speed on this project's machine: 0.8e6 to
# 1.5e6 atom-steps per second per core, single rank, loaded and unloaded):
#   atoms: 7500 (r = 2) to 11700 (r = 1.25, f_L = 0.25) flowing grains + ~500 base grains;
#   steps: 4000 sqrt(d/g) of flow / dt 1e-4 = 4e7, plus up to 5e6 for settling;
#   => 3.5e11 to 5.5e11 atom-steps = 65 to 190 core-hours per scene, i.e. about 5 to 16 hours
#      on the profile's 16 MPI ranks (assuming ~75 % parallel efficiency; not measured at 16);
#      about 1300 core-hours for the 11 scenes. The reduce, calibrate and solve jobs add minutes.
#   disk: ~800 dump frames x ~10^4 grains with stresses, about 1 to 1.5 GB per scene.
# r = 1.25 segregates slowly: if y_com_L has not levelled off by t = 4000, raise dem.run_time
# (this reruns those DEM scenes from the start: a run folder never mixes two scenes).
sweep:
  # r = 1.25, 1.5, 2 from each initial configuration at equal composition (paper figs. 1, 3, 4)
  - size_ratios: [1.25, 1.5, 2.0]
    initial: [lnb, snb, mixed]
    f_large: [0.5]
    angles_deg: [25.0]
  # r = 1.25, small-rich and large-rich mixtures from LNB (paper fig. 2)
  - size_ratios: [1.25]
    initial: [lnb]
    f_large: [0.25, 0.75]
    angles_deg: [25.0]

scene:
  flow: {height: 30.0}          # the DEM's target layer height (dem.layer_height: null)
  dem:
    box: {x: 20.0, y: 20.0}
    run_time: 4000.0
    dump_interval: 5.0
    stress: true                # stresses in the dumps: mu(I) and I from the DEM for calibration

resources:
  dem_ranks: 8                  # local runs; profiles/slurm sets 16 per DEM job
