$schema: "https://json-schema.org/draft/2020-12/schema"
$id: config.schema.yaml
title: pysegregate workflow configuration
description: >
  The Snakemake workflow's config (config/config.yaml, config/paper.yaml). `sweep` lists the
  scenes; `scene` holds the sections every scene shares (the same sections as a scene file, see
  scene.schema.yaml, minus `mixture` and the angle, which the sweep sets); `resources` sets how
  jobs run. Each scene is then validated in full by pysegregate.load_scene.
type: object
additionalProperties: false
required: [sweep]
properties:
  sweep:
    description: >
      The scenes to run, as a list of blocks; each block is the full product size_ratios x initial x
      f_large x angles_deg (binary mixtures) or mixtures x initial x angles_deg (any species). A
      scene listed by two blocks runs once.
    type: array
    minItems: 1
    items:
      type: object
      additionalProperties: false
      oneOf:
        - required: [size_ratios, initial, f_large, angles_deg]
          not: {required: [mixtures]}
        - required: [mixtures, initial, angles_deg]
          not: {anyOf: [{required: [size_ratios]}, {required: [f_large]}]}
      properties:
        mixtures:
          description: >
            Named mixtures of the block (instead of size_ratios and f_large): each a name, which
            starts the scene ids (ternary_mixed_th25), and its species as in a scene's
            mixture.species.
          type: array
          minItems: 1
          items:
            type: object
            additionalProperties: false
            required: [name, species]
            properties:
              name: {description: Name of the mixture (the start of its scene ids)., type: string, pattern: "^[a-z][a-z0-9-]*$", maxLength: 40}
              species: {$ref: "scene.schema.yaml#/properties/mixture/properties/species"}
        size_ratios:
          description: Size ratios r = d_L / d of the block (each 1 <= r <= 10).
          type: array
          minItems: 1
          uniqueItems: true
          items: {$ref: "scene.schema.yaml#/properties/mixture/properties/size_ratio"}
        initial:
          description: >
            Initial configurations of the block: lnb (large near base), snb (small near base),
            mixed, or a list of species names from the base up (blocks of mixtures).
          type: array
          minItems: 1
          uniqueItems: true
          items:
            oneOf:
              - {type: string, enum: [lnb, snb, mixed]}
              - {type: array, minItems: 2, items: {type: string}}
        f_large:
          description: Mean large-species volume fractions of the block (each 0 < f_L < 1).
          type: array
          minItems: 1
          uniqueItems: true
          items: {$ref: "scene.schema.yaml#/properties/mixture/properties/f_large"}
        angles_deg:
          description: Chute inclinations of the block in degrees (each 0 < theta < 90).
          type: array
          minItems: 1
          uniqueItems: true
          items: {$ref: "scene.schema.yaml#/properties/flow/properties/angle_deg"}
        seeds:
          description: >
            DEM seeds (dem.seed: random base and initial fill) of every scene of the block. Omitted or
            one seed: one DEM run per scene in results/<scene-id>/dem/ (with the scene's dem.seed, or
            this one). Several: one run per seed in results/<scene-id>/dem_seed<k>/, and the reduction
            averages them into results/<scene-id>/fields.nc (the seed-to-seed standard error of the
            mean in the variables <name>_sem).
          type: array
          minItems: 1
          uniqueItems: true
          items: {$ref: "dem.schema.yaml#/properties/seed"}
        scene:
          description: >
            Scene sections for the scenes of this block only, merged key by key over the shared
            `scene` (e.g. `scene: {dem: {run_time: 3000}}` for a slowly segregating size ratio).
          $ref: "#/properties/scene"
        tag:
          description: >
            Label of a variant of the block's sweep points (e.g. `ramp` for another flow start),
            appended to their scene ids (r2_fL0.5_lnb_th25_ramp), so that one config can hold the
            same points with different scene sections. Held-out fits use only scenes of the same
            size ratio and tag.
          type: string
          pattern: "^[a-z0-9][a-z0-9-]*$"
          maxLength: 40
        fields_from:
          description: >
            Where the reduced DEM fields (results/<scene-id>/fields.nc) of the block's scenes come
            from: `dem` runs the DEM and reduces its dumps; `data` copies the reference fields
            shipped with the package (pysegregate.data, or `data_dir`), so that calibrate, solve
            and compare run without any DEM. The scene's own DEM settings are then not used.
          type: string
          enum: [dem, data]
          default: dem
  data_dir:
    description: >
      Folder of reference fields (<scene-id>.nc, as pysegregate.data.pack writes them): where the
      blocks with `fields_from: data` read them and where `ship_data` writes them; null: the
      current campaign's, shipped with the package (data/).
    type: [string, "null"]
    default: null
  scene:
    description: >
      Scene sections shared by every scene of the sweep; the keys, types and ranges are those of
      scene.schema.yaml (closure sections are checked per model by pysegregate.load_scene).
    type: object
    additionalProperties: false
    default: {}
    properties:
      flow:
        description: The chute and the layer; the angle is not set here but by the sweep.
        type: object
        additionalProperties: false
        default: {}
        properties:
          height: {$ref: "scene.schema.yaml#/properties/flow/properties/height"}
          phi: {$ref: "scene.schema.yaml#/properties/flow/properties/phi"}
      rheology: {$ref: "scene.schema.yaml#/properties/rheology"}
      segregation: {$ref: "scene.schema.yaml#/properties/segregation"}
      diffusion: {$ref: "scene.schema.yaml#/properties/diffusion"}
      momentum: {$ref: "scene.schema.yaml#/properties/momentum"}
      continuum: {$ref: "scene.schema.yaml#/properties/continuum"}
      dem: {$ref: "dem.schema.yaml"}
      reduce: {$ref: "reduce.schema.yaml"}
  analysis:
    description: >
      Settings of calibrate, compare and the figures (options of `pysegregate calibrate`,
      `pysegregate compare` and `pysegregate plot`).
    type: object
    additionalProperties: false
    default: {}
    properties:
      window:
        description: The part of the DEM data the model is fitted to and compared with.
        type: object
        additionalProperties: false
        default: {}
        properties:
          exclude_base:
            description: Leave out bins within this height of the base, in d (the solids fraction drops there).
            type: number
            minimum: 0
            maximum: 1000
            default: 2.0
          exclude_surface:
            description: Leave out bins within this depth of the free surface, in d.
            type: number
            minimum: 0
            maximum: 1000
            default: 3.0
      calibrate:
        description: Least-squares fit of the closure parameters to each scene's DEM fields.
        type: object
        additionalProperties: false
        default: {}
        properties:
          target:
            description: >
              Fit the centres of mass y_com(t) (default: it predicted held-out DEM scenes best,
              docs/calibration.md), the bulk f_L(y, t), or both.
            type: string
            enum: [f_L, y_com, both]
            default: y_com
          rheology:
            description: Take the inertial number from the DEM fields (dem) or keep the scene's mu(I) (scene).
            type: string
            enum: [dem, scene]
            default: dem
          free:
            description: >
              Parameters to fit, as section.key (e.g. segregation.alpha0); null fits every
              parameter the closures use (alpha0 or q, b or D). The others keep the scene's value.
            type: [array, "null"]
            minItems: 1
            uniqueItems: true
            items:
              description: A closure parameter, section.key.
              type: string
              pattern: "^[a-z_]+\\.[A-Za-z0-9_]+$"
            default: null
          bootstrap:
            description: Number of bootstrap refits for the parameter uncertainty (0 = none).
            type: integer
            minimum: 0
            maximum: 10000
            default: 0
      compare:
        description: Metrics of the prediction against the DEM.
        type: object
        additionalProperties: false
        default: {}
        properties:
          steady_fraction:
            description: The steady value is the mean over this last fraction of the time range.
            type: number
            exclusiveMinimum: 0
            maximum: 1
            default: 0.1
          level:
            description: Fraction of the final segregation whose time is reported as t90.
            type: number
            exclusiveMinimum: 0
            exclusiveMaximum: 1
            default: 0.9
      summary_metric:
        description: Dotted key of the metrics.json value drawn in the sweep summary figure (e.g. rms_y_com_L, t90.ratio).
        type: string
        minLength: 1
        default: rms_y_com_L
  resources:
    description: How the jobs run on this machine (a cluster profile may override them per rule).
    type: object
    additionalProperties: false
    default: {}
    properties:
      dem_ranks:
        description: >
          MPI ranks (cores) of one DEM job (`pysegregate dem --ranks`, which starts LAMMPS under the
          mpich wheel's mpiexec; the box is split along x and y only). A cluster profile may set
          the rule's `tasks` resource instead (profiles/slurm).
        type: integer
        minimum: 1
        maximum: 4096
        default: 1
