# The paper's scenes at full size, for a cluster (Kumawat & Tripathi: base 20 d x 20 d, settled
# layer H ~ 30 d, theta = 25 deg, e = 0.88, friction 0.5; the DEM schema's defaults are these
# values, with kn = 2e5 m g/d and dt = 1e-4 sqrt(d/g), which the paper does not state).
#   snakemake --profile profiles/slurm --configfile config/paper.yaml
#
# Estimated cost per scene, from `nice -n 5 python benchmarks/bench_dem.py` (default contact
# hooke_pairwise, kn 2e5, dt 1e-4, on this project's 2-core machine):
#   atoms: 4849 (r = 2, f_L = 0.75) to 11950 (r = 1.25, f_L = 0.25), base included;
#   steps: 4000 sqrt(d/g) of flow / dt 1e-4 = 4e7, plus about 4e5 for settling;
#   => 2.0e11 to 4.8e11 atom-steps; at 8.3e6 atom-steps per CPU second (measured for the
#      8371-atom system serially, 6.1e6 for `granular` in the same rounds) that is 6.6 to 16 h per
#      scene on one free core (r = 1.5, f_L = 0.5: 12 h), about 4.4 to 11 h on 2 free ranks (2
#      ranks were 1.5x faster than 1 on the idle machine); on the slurm profile's 16 ranks about
#      0.6 to 1.4 h at 75 % parallel efficiency (not measured at 16). On this machine, shared and
#      loaded, the wall time was 3x longer; idle (LAMMPS loop rate 1.1e7 atom-steps/s serial,
#      1.55e7 on 2 ranks at 8371 atoms) 5.1 to 12.5 h serial, 3.5 to 8.7 h on 2 ranks.
#      The reduce, calibrate and solve jobs add minutes.
#   measured at full size (r = 1.25, mixed, 10379 atoms, 100 sqrt(d/g) of flow after 45 of settling,
#   docs/reference-data.md): 5.9e6 atom-steps per CPU second on the shared machine, i.e. about
#   20 h for its 4000 sqrt(d/g) on one core.
#   disk: ~800 dump frames x ~10^4 grains with stresses, about 1 to 1.5 GB per scene.
# r = 1.25 segregates slowly: if y_com_L has not levelled off by t = 4000, raise dem.run_time:
# each DEM run continues from its newest checkpoint (the trajectory is the one a longer run made in
# one go follows), so the time already simulated is kept.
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
