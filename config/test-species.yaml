# Tiny config for the workflow test of mixtures of N species: a ternary mixture (1 : 1.5 : 2),
# mixed and stratified, seconds of DEM each (soft contacts, 80 sqrt(d/g) of flow). It checks the
# plumbing of species through every stage, not the physics.
sweep:
  - mixtures:
      - name: ternary
        species:
          - {name: small, diameter: 1.0, density: 1.0, fraction: 0.4}
          - {name: medium, diameter: 1.5, density: 2.0, fraction: 0.3}
          - {name: large, diameter: 2.0, density: 1.0, fraction: 0.3}
    initial: [mixed, [large, medium, small]]
    angles_deg: [25.0]
scene:
  flow: {height: 6.0}
  dem:
    box: {x: 6.0, y: 6.0}
    contact: {model: hooke_pairwise, kn: 5000.0}
    dt: 1.5e-3
    settle: {max_time: 50.0, ke_threshold: 1.0e-4}
    run_time: 80.0
    dump_interval: 5.0
    checkpoint_interval: 40.0
    progress_interval: 20.0
  continuum: {cells: 24}
analysis:
  window: {exclude_base: 1.0, exclude_surface: 1.0}
  calibrate: {target: both, free: [segregation.alpha0]}
  summary_metric: rms_f_bulk_overall
resources:
  dem_ranks: 1
