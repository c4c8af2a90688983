# A ternary size mixture (diameters 1 : 1.5 : 2, equal volume fractions, equal density) on the
# paper's chute, started upside down (large grains at the base, small ones on top); the
# particle-force model of N species with the quasi-steady flow. Solve it with
#   pysegregate solve examples/continuum_ternary.yaml -o ternary.nc
# (about a second); ternary.nc holds f(time, species, y) and y_com(time, species).
mixture:
  species:
    - {name: small, diameter: 1.0, density: 1.0, fraction: 0.3333333333333333}
    - {name: medium, diameter: 1.5, density: 1.0, fraction: 0.3333333333333333}
    - {name: large, diameter: 2.0, density: 1.0, fraction: 0.3333333333333334}
  initial: [large, medium, small]
flow: {angle_deg: 25.0, height: 15.0}
segregation: {model: particle_force}   # alpha0 of each species from the intruder force (null)
diffusion: {model: shear_rate, b: 0.04}
continuum: {cells: 100, t_end: 2000.0, n_out: 41}
