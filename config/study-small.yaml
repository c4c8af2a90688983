# Small speed-accuracy study for CI (pysegregate study config/study-small.yaml -o study-small/):
# every stage's machinery on tiny cases, in seconds. Not for choosing settings: see config/study.yaml.
name: small
description: CI preset of the speed-accuracy study (tiny cases; the numbers are not for choosing settings)
scene:
  mixture: {size_ratio: 1.5, f_large: 0.5, initial: mixed}
  flow: {angle_deg: 25.0, height: 20.0}
  continuum: {t_end: 10000.0, n_out: 21}
stages:
  continuum:
    reference: {continuum.cells: 100, continuum.rtol: 1.0e-6, momentum.model: transient}
    knobs:
      continuum.cells: [25, 50]
      continuum.rtol: [1.0e-2]
      momentum.model: [quasi_steady]
  reduction:
    truth: {continuum: {cells: 100, rtol: 1.0e-6}}
    synthetic: {box: 5.0, t_start: 0.0, t_end: 2000.0, dump_interval: 200.0, persistence: 0.1}
    seeds: [1, 2]
    window: [2.0, 17.0]
    reference: {reduce.bin_width: 0.5, reduce.time_window: 0.0}
    knobs:
      reduce.bin_width: [2.0]
      reduce.time_window: [600.0]
presets:
  quick:
    description: fastest settings whose errors stay below the noise of a small DEM run
    settings: {continuum.cells: 50, continuum.rtol: 1.0e-3, momentum.model: quasi_steady, reduce.bin_width: 1.0}
