# A density-bidisperse mixture of equal sizes (density ratio 2, half and half), started heavy on
# top: the heavy grains sink through the light ones. Solve it with
#   pysegregate solve examples/continuum_density.yaml -o density.nc
# (about a second; the layers swap within some 3000 sqrt(d/g)). With equal sizes only the
# buoyancy part of the particle-force drift acts; its drag coefficient c sets the speed (fit it
# to DEM fields: pysegregate calibrate).
mixture:
  species:
    - {name: light, diameter: 1.0, density: 1.0, fraction: 0.5}
    - {name: heavy, diameter: 1.0, density: 2.0, fraction: 0.5}
  initial: [light, heavy]
flow: {angle_deg: 25.0, height: 15.0}
segregation: {model: particle_force}
diffusion: {model: shear_rate, b: 0.04}
continuum: {cells: 100, t_end: 10000.0, n_out: 41}
