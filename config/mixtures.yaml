# Reference DEM campaign of mixtures of N species, in the reference box (10 d x 10 d x 15 d) with
# the reference protocol (settled to KE < 1e-6 m g d; the stratified ternary and density starts
# tilted from rest; the other starts kicked by a velocity ramp at the tilt, the smallest that started
# every seed measured: 1 sqrt(g d) for the ternary mixed start (2 of 3 beds stayed jammed tilted
# from rest, seed 1 with the 0.25 ramp) and both opposed starts (the mixed seed 3 stays jammed
# with it and runs away with 2, see below), 0.25 for the mixed density start (all 3 seeds flow with it);
# a bed that stays jammed ends early and is reported stopped) and 3 seeds each:
# a ternary size mixture (1 : 1.5 : 2, equal volume fractions) from mixed and from
# [large, medium, small]; equal sizes of density ratio 2 from mixed and heavy on top; r = 2 with
# the large grains 3 times as dense (size lifts them, density sinks them), mixed and with the
# dense large grains on top, at 23 deg (the one angle measured where it flows steadily). Run times
# and costs: docs/reference-data.md (the mixtures campaign).
#   PYTHONPATH=$PWD nohup nice -n 10 snakemake --cores 2 --configfile config/mixtures.yaml \
#       --keep-going > mixtures.log 2>&1 &
# `snakemake --cores 1 ship_data --configfile config/mixtures.yaml` packs finished scenes into
# data/mixtures/ (data_dir below; every scene of it is shipped).
sweep:
  - mixtures:
      - &ternary
        name: ternary
        species:
          - {name: small, diameter: 1.0, density: 1.0, fraction: 0.3333333333333333}
          - {name: medium, diameter: 1.5, density: 1.0, fraction: 0.3333333333333333}
          - {name: large, diameter: 2.0, density: 1.0, fraction: 0.3333333333333334}
    initial: [[large, medium, small]]
    angles_deg: [25.0]
    seeds: [1, 2, 3]
    scene: {dem: {run_time: 2500.0}}    # at 1500 the medium grains still sank 0.22 d per quarter
  - mixtures: [*ternary]
    initial: [mixed]
    angles_deg: [25.0]
    seeds: [1, 2, 3]
    # 0.25 left seed 1 jammed; at 1500 the large grains still rose 0.20 d between the last two quarters
    scene: {dem: {run_time: 2500.0, start: {method: ramp, surface_velocity: 1.0}}}
  - mixtures:
      - &density
        name: density
        species:
          - {name: light, diameter: 1.0, density: 1.0, fraction: 0.5}
          - {name: heavy, diameter: 1.0, density: 2.0, fraction: 0.5}
    initial: [[light, heavy]]
    angles_deg: [25.0]
    seeds: [1, 2, 3]
    # seed 1 at 2000: the light-heavy gap crosses zero at t = 620 and still grows 0.45 d per 200
    # at the end, relaxing with a time of about 900, so it levels off near t = 5000
    scene: {dem: {run_time: 5000.0}}
  - mixtures: [*density]
    initial: [mixed]
    angles_deg: [25.0]
    seeds: [1, 2, 3]
    # the heavy-on-top start levels off by t = 3200; the mixed start has no inversion to make
    scene: {dem: {run_time: 4000.0, start: {method: ramp, surface_velocity: 0.25}}}
  - mixtures:
      - &opposed
        name: opposed
        species:
          - {name: small, diameter: 1.0, density: 1.0, fraction: 0.5}
          - {name: large, diameter: 2.0, density: 3.0, fraction: 0.5}
    initial: [mixed]
    # no steady dense flow at 25 deg: the mixed start (seed 1) accelerated to a bulk u_x of 23
    # sqrt(g d) (quarters of 1500: 5.3, 15.0, 20.5, 22.8); at 24 deg it accelerated as well once
    # started (2.2, 4.2, 5.0, 6.5 over 600), at 22 deg it stopped, and the 0.25 ramp left it jammed
    # at 22 and 24 deg. At 23 deg seeds 1 and 2 flow steadily (u_x 2.6-2.8 with the 1 sqrt(g d)
    # ramp, seed 1 also with 2), but seed 3 stayed jammed with 1 and accelerated with 2 (quarters of
    # 400: 2.0, 3.7, 4.7, 6.1): 23 deg is at the edge of steady flow. Seed 3 has no steady dense
    # flow here, so the ensemble is of seeds that flow steadily (1, 2, 4), and a run of this block
    # must be checked for its flow outcome. A base of large grains does not widen the window: at
    # 25 deg on it the bed, tilted from rest, accelerated (KE per grain 110 at t = 150, 510 at 390).
    # At 1500 the centres of mass of seed 1 still drift (0.08 d between the last two quarters),
    # hence 3000.
    angles_deg: [23.0]
    seeds: [1, 2, 4]
    scene: {dem: {run_time: 3000.0, start: {method: ramp, surface_velocity: 1.0}}}
  - mixtures: [*opposed]
    initial: [[small, large]]
    angles_deg: [23.0]
    # seeds 1 and 2 flow steadily (bulk u_x 2.6-2.9); seed 3 ran away (KE per grain 28 at t = 400,
    # 104 at 1385), so this ensemble too is of seeds that flow steadily
    seeds: [1, 2, 4]
    scene: {dem: {run_time: 3000.0, start: {method: ramp, surface_velocity: 1.0}}}

scene:
  flow: {height: 15.0}
  dem:
    box: {x: 10.0, y: 10.0}
    contact: {kn: 20000.0}
    dt: 5.0e-4
    settle: {max_time: 300.0, ke_threshold: 1.0e-6}
    start: {method: rest}
    outcome: {end_when_stopped: true}
    dump_interval: 5.0
    checkpoint_interval: 100.0
    progress_interval: 5.0
    stress: true

analysis:
  calibrate: {target: y_com}
  summary_metric: rms_f_bulk_overall

resources:
  dem_ranks: 1

data_dir: data/mixtures          # where ship_data packs this campaign's scenes
