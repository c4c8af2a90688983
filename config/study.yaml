# Full speed-accuracy study (pysegregate study config/study.yaml -o study/): about an hour on two
# shared cores, resumable. Each stage's reference is the most accurate setting this machine can
# afford (see reference_note); every other row changes one setting of it.
name: full
description: >
  Cost against error, knob by knob, for the continuum solver, the reduction and the DEM. One scene:
  r = 1.5, f_L = 0.5, theta = 25 deg. Errors in y_com_L(t) and f_L(y, t) against each stage's reference.
scene:
  mixture: {size_ratio: 1.5, f_large: 0.5, initial: mixed}
  flow: {angle_deg: 25.0, height: 30.0}
  continuum: {t_end: 20000.0, n_out: 41}
stages:
  continuum:
    reference_note: >
      transient momentum coupled both ways, 1600 cells, rtol 1e-7 (doubling the cells from 800 moved
      y_com_L by 1e-5 d; rtol 1e-6 -> 1e-7 by 1e-5 d), H = 30 d, t = 0..20000 sqrt(d/g), 41 output times
    repeats: 3
    timeout_s: 300
    reference: {continuum.cells: 1600, continuum.rtol: 1.0e-7, momentum.model: transient}
    knobs:
      continuum.cells: [25, 50, 100, 200, 400, 800]
      continuum.rtol: [1.0e-2, 1.0e-3, 1.0e-4, 1.0e-5, 1.0e-6]
      momentum.model: [quasi_steady, auto]
  reduction:
    reference_note: >
      synthetic grains drawn from a known f_L(y, t) (continuum solution, 300 cells) in a 10 d x 10 d x 30 d
      box, 4 seeds, 201 frames 20 sqrt(d/g) apart, grain quantiles correlated over ~25 frames;
      reference settings bin width 0.25 d, no time window. truth_* columns are errors against the exact field.
    truth: {continuum: {cells: 300, rtol: 1.0e-6}}
    synthetic: {box: 10.0, t_start: 0.0, t_end: 4000.0, dump_interval: 20.0, persistence: 0.2}
    seeds: [1, 2, 3, 4]
    window: [3.0, 26.0]
    reference: {reduce.bin_width: 0.25, reduce.time_window: 0.0}
    knobs:
      reduce.bin_width: [0.5, 1.0, 2.0, 4.0]
      reduce.time_window: [50.0, 100.0, 200.0, 500.0, 1000.0]
  dem:
    reference_note: >
      the paper's contact (kn = 2e5 m g/d, dt = 1e-4 sqrt(d/g), e = 0.88 for every pair: pair_style granular
      with coeff_restitution), on the smallest box this machine can afford for many runs: 5 d x 5 d base,
      8 d layer, LNB start, 40 sqrt(d/g) of flow after the tilt, dumps every 2 sqrt(d/g), 3 seeds (other rows 2 seeds)
    scene:
      # the continuum check refuses angles outside the placeholder mu(I) range for the quasi-steady
      # model; the transient model only warns, so DEM scenes at any angle validate
      momentum: {model: transient}
      mixture: {initial: lnb}
      flow: {height: 8.0}
      dem:
        box: {x: 5.0, y: 5.0}
        settle: {max_time: 100.0}
        run_time: 40.0
        dump_interval: 2.0
        checkpoint_interval: 20.0
        progress_interval: 10.0
    reference_seeds: [1, 2, 3]
    seeds: [1, 2]
    workers: 2
    window: [1.0, 6.0]
    reference: {dem.contact.kn: 200000.0, dem.dt: 1.0e-4, dem.contact.model: granular}
    knobs:
      stiffness:
        - {label: "2e5, dt 2e-4", set: {dem.dt: 2.0e-4}}
        - {label: "2e4, dt 5e-4", set: {dem.contact.kn: 20000.0, dem.dt: 5.0e-4}}
        - {label: "5e3, dt 1e-3", set: {dem.contact.kn: 5000.0, dem.dt: 1.0e-3}}
      dem.contact.model: [hooke_history]
      base_area:
        - {label: "6x6", set: {dem.box.x: 6.0, dem.box.y: 6.0}}
      dem.layer_height: [10.0]
      dem.dump_interval: [10.0]
presets:
  quick:
    description: >
      seconds: coarse continuum grid and loose tolerance with the quasi-steady model; 1 d bins with a
      100 sqrt(d/g) window; soft DEM contacts (kn = 2e4, dt = 5e-4)
    settings: {continuum.cells: 50, continuum.rtol: 1.0e-3, momentum.model: quasi_steady,
               reduce.bin_width: 1.0, reduce.time_window: 100.0, dem.contact.kn: 20000.0, dem.dt: 5.0e-4}
  standard:
    description: >
      errors well below DEM noise: 200 cells, rtol 1e-4, momentum chosen automatically; 1 d bins, no window;
      kn = 2e5 with dt = 2e-4
    settings: {continuum.cells: 200, continuum.rtol: 1.0e-4, momentum.model: auto,
               reduce.bin_width: 1.0, reduce.time_window: 0.0, dem.dt: 2.0e-4}
  paper:
    description: the paper's settings (kn = 2e5, dt = 1e-4, transient continuum on 800 cells, rtol 1e-6)
    settings: {continuum.cells: 800, continuum.rtol: 1.0e-6, momentum.model: transient, dem.dt: 1.0e-4}
