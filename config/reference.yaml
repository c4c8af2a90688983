# Reference DEM campaign: the paper's 11 scenes (r = 1.25, 1.5, 2 from LNB, SNB and mixed at
# f_L = 0.5; r = 1.25 from LNB at f_L = 0.25 and 0.75; 25 deg) in a 10 d x 10 d x 15 d box, with the
# paper's protocol (settled to KE < 1e-6 m g d, flow started by tilting only, where the bed
# flows so) and 3 seeds each;
# plus tagged variants of the LNB start: `ramp` (the old start, a velocity ramp at the tilt) and
# `base-large` (a base of large grains) test the protocol; `paper-box` (20 d x 20 d, H ~ 30 d) and
# `tall` (10 d x 10 d, H ~ 30 d), one seed each, the box. Sizes and costs: docs/performance.md.
#   PYTHONPATH=$PWD nohup nice -n 10 snakemake --cores 2 --configfile config/reference.yaml \
#       --keep-going > campaign.log 2>&1 &
# Interrupted? Run the same command again (after `snakemake --unlock ...`): each DEM run resumes
# from its newest checkpoint. `snakemake --cores 1 ship_data --configfile config/reference.yaml`
# packs every finished scene into data/. Keys: config/schema/config.schema.yaml.
sweep:
  # the protocol study first: r = 2 and 1.5 from LNB, tilted from rest and with the ramp
  - {size_ratios: [2.0], initial: [lnb], f_large: [0.5], angles_deg: [25.0], seeds: [1, 2, 3],
     scene: &r2 {dem: {run_time: 1200.0}}}
  - {size_ratios: [2.0], initial: [lnb], f_large: [0.5], angles_deg: [25.0], seeds: [1, 2, 3],
     tag: ramp, scene: {dem: {run_time: 1200.0, start: {method: ramp}}}}
  - {size_ratios: [1.5], initial: [lnb], f_large: [0.5], angles_deg: [25.0], seeds: [1, 2, 3],
     scene: &r15 {dem: {run_time: 3000.0}}}
  # (the r = 1.5 LNB mean still rose 0.43 d between the last two quarters of 2000 sqrt(d/g): 3000;
  # the ramp variant compares with the first 2000 of the rest runs, benchmarks/protocol.py --until)
  - {size_ratios: [1.5], initial: [lnb], f_large: [0.5], angles_deg: [25.0], seeds: [1, 2, 3],
     tag: ramp, scene: {dem: {run_time: 2000.0, start: {method: ramp}}}}
  # the base made of large grains (d_L), against the base of small grains of the same starts
  - {size_ratios: [2.0], initial: [lnb], f_large: [0.5], angles_deg: [25.0], seeds: [1, 2, 3],
     tag: base-large, scene: {dem: {run_time: 1200.0, base_diameter: 2.0}}}
  # the paper's box (20 d x 20 d, settled H ~ 30 d) and the step between (10 d x 10 d, H ~ 30 d),
  # one seed each: about 7500 and 1900 grains; the tall box was not steady at 2000 or 4000 sqrt(d/g)
  # and was at 6000 (t90 2310, four times the reference box's), so both run 6000 (the paper's box
  # is steady there too, t90 2220); the runs shipped after the tall box are reduced to 10 sqrt(d/g)
  # window means (`reduce.time_window`) to fit data/
  - {size_ratios: [2.0], initial: [lnb], f_large: [0.5], angles_deg: [25.0], seeds: [1],
     tag: paper-box, scene: {flow: {height: 30.0}, dem: {run_time: 6000.0, box: {x: 20.0, y: 20.0}},
                             reduce: &window {time_window: 10.0}}}
  - {size_ratios: [2.0], initial: [lnb], f_large: [0.5], angles_deg: [25.0], seeds: [1],
     tag: tall, scene: {flow: {height: 30.0}, dem: {run_time: 6000.0}}}
  # the same two boxes at r = 1.25 (about 10000 and 2500 grains; t90 is 1850 at H = 15); the tall
  # box was not steady at 8000 (y_com,L rose 1.3 d between the last two quarters, limit 0.63 d) and
  # its 2000-block means approach their end value with a time constant of about 2500, which meets
  # the criterion near t = 12000-13000, so both run 13000 (the tall box in 20 sqrt(d/g) window means;
  # steady at 13000, drift 0.55 d against 0.67 d); the paper's box dilates beyond 5 d of head room
  # at its fastest (t ~ 500), so its bins reach 10 d above the settled layer
  - {size_ratios: [1.25], initial: [lnb], f_large: [0.5], angles_deg: [25.0], seeds: [1],
     tag: paper-box, scene: {flow: {height: 30.0}, dem: {run_time: 13000.0, box: {x: 20.0, y: 20.0}},
                             reduce: {<<: *window, y_margin: 10.0}}}
  - {size_ratios: [1.25], initial: [lnb], f_large: [0.5], angles_deg: [25.0], seeds: [1],
     tag: tall, scene: {flow: {height: 30.0}, dem: {run_time: 13000.0}, reduce: {time_window: 20.0}}}
  # the rest of the paper's scenes
  # r = 2 SNB and mixed beds can stay jammed when tilted from rest (1 of 3 SNB, 2 of 3 mixed seeds,
  # benchmarks/start_from_rest.py); SNB starts with the 0.25 sqrt(g d) ramp that started every seed;
  # with it mixed seed 1 crept and jammed again by t = 50, so the mixed start takes the 1 sqrt(g d)
  # ramp (which changes nothing measurable from LNB, docs/verdict.md) and ends a jammed run early
  - {size_ratios: [2.0], initial: [snb], f_large: [0.5], angles_deg: [25.0], seeds: [1, 2, 3],
     scene: {dem: {run_time: 1200.0, start: {method: ramp, surface_velocity: 0.25}}}}
  - {size_ratios: [2.0], initial: [mixed], f_large: [0.5], angles_deg: [25.0], seeds: [1, 2, 3],
     scene: {dem: {run_time: 1200.0, start: {method: ramp, surface_velocity: 1.0}, outcome: {end_when_stopped: true}}}}
  - {size_ratios: [1.5], initial: [mixed], f_large: [0.5], angles_deg: [25.0], seeds: [1, 2, 3], scene: *r15}
  # r = 1.5 SNB: at 3000 its seed mean still rose by 0.07 d between the last two quarters (6.5 sem)
  - {size_ratios: [1.5], initial: [snb], f_large: [0.5], angles_deg: [25.0], seeds: [1, 2, 3],
     scene: {dem: {run_time: 4000.0}}}
  # r = 1.25 mixed: at 3000 its seed mean still rose by 0.18 d over the last quarter (limit 0.17 d)
  - {size_ratios: [1.25], initial: [lnb, snb, mixed], f_large: [0.5], angles_deg: [25.0], seeds: [1, 2, 3],
     scene: &r125 {dem: {run_time: 4000.0}}}
  - {size_ratios: [1.25], initial: [lnb], f_large: [0.75], angles_deg: [25.0], seeds: [1, 2, 3], scene: *r125}
  - {size_ratios: [1.25], initial: [lnb], f_large: [0.25], angles_deg: [25.0], seeds: [1, 2, 3],
     scene: {dem: {run_time: 6000.0}}}

scene:
  flow: {height: 15.0}          # also the DEM's target layer height (dem.layer_height: null)
  dem:
    box: {x: 10.0, y: 10.0}
    contact: {kn: 20000.0}
    dt: 5.0e-4
    settle: {max_time: 300.0, ke_threshold: 1.0e-6}
    start: {method: rest}
    dump_interval: 5.0
    checkpoint_interval: 100.0
    progress_interval: 5.0
    stress: true                # mu = tau/P and I from the DEM's own stresses

analysis:
  calibrate: {target: y_com}

resources:
  dem_ranks: 1                  # two DEM runs at once on two cores
