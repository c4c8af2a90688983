# The paper's scenes at full size, for a cluster (Kumawat & Tripathi: base 20 d x 20 d, H ~ 30 d,
# theta = 25 deg). Run: snakemake --configfile config/paper.yaml --profile profiles/slurm
sweep:
  # r = 1.25, 1.5, 2 from each initial configuration, equal composition (paper figs. 1, 3, 4)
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
  flow: {height: 30.0}
resources:
  dem_ranks: 8
