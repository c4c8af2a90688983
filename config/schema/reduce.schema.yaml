$schema: "https://json-schema.org/draft/2020-12/schema"
$id: reduce.schema.yaml
title: Reduction settings of a scene
description: >
  How DEM dumps are binned and averaged into depth profiles (`pysegregate reduce`). Heights are
  measured from the top of the rough base (metadata `base_top`), in d; times in sqrt(d/g).
type: object
additionalProperties: false
default: {}
properties:
  bin_width:
    description: Width of the wall-normal bins in d. Grains are split among bins by their exact sphere-slab volumes.
    type: number
    exclusiveMinimum: 0
    maximum: 10
    default: 1.0
  y_min:
    description: >
      Lower edge of the first bin, as a height above the base top in d. Negative values take in
      the grains sitting in the gaps of the rough base; mass below the range is reported as
      `mass_below`.
    type: number
    minimum: -20
    maximum: 0
    default: 0.0
  y_max:
    description: >
      Upper edge of the bin range above the base top in d, fixed for the whole run (never taken
      from a shrink-wrapped box). null = settled layer height (metadata `layer_height`) plus
      `y_margin`, rounded up to whole bins. Mass above the range is reported as `mass_above`.
    type: [number, "null"]
    exclusiveMinimum: 0
    maximum: 10000
    default: null
  y_margin:
    description: Head room above the settled layer height in d, used when y_max is null (the flowing layer dilates).
    type: number
    minimum: 0
    maximum: 1000
    default: 5.0
  stress:
    description: >
      Stress fields (pressure, shear_stress, inertial_number, mu and their trace/3 variants):
      auto = when the dump carries the c_stress columns; true = required (error if the dump lacks
      them); false = skipped.
    type: [string, boolean]
    enum: [auto, true, false]
    default: auto
  remove_streaming_stress:
    description: >
      LAMMPS compute stress/atom includes the kinetic term m v v with the full velocity; remove the
      bin's mean-flow part (m u_x^2 from xx, m u_x u_z from xz) so that the trace/3 pressure is not
      inflated by the downslope flow. Set false if the DEM's stress has no kinetic term (the
      wall-normal pressure is unaffected either way).
    type: boolean
    default: true
  time_window:
    description: >
      Averaging window in sqrt(d/g): frames with times in [k w, (k+1) w) are averaged (bin sums
      first, fields after). 0 keeps every dump frame.
    type: number
    minimum: 0
    maximum: 1.0e+6
    default: 0.0
  lateral_columns:
    description: >
      Resolve the flow direction as well: the box is cut into this many equal columns along x
      (down-slope) and each species' centre of mass is taken in each column, y_com_x(time,
      species, x), with its spread across the columns, y_com_spread(time, species) (the standard
      deviation over x), which a two-dimensional overturn of the layer (plumes) raises above the
      noise of the grain numbers. 0 for none.
    type: integer
    minimum: 0
    maximum: 256
    default: 0
  free_surface_fraction:
    description: >
      Free-surface criterion: the surface is where the solids fraction falls to this fraction of
      its bulk value (mean over 1/4 to 3/4 of twice the solids' mean height), interpolated between
      bin centres.
    type: number
    exclusiveMinimum: 0
    exclusiveMaximum: 1
    default: 0.5
  keep_good_frames:
    description: >
      On a truncated or corrupted dump file, reduce the frames read before the bad one (and drop
      the later files) instead of failing; the output attribute `incomplete` records what was left
      out.
    type: boolean
    default: false
