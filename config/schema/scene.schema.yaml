$schema: "https://json-schema.org/draft/2020-12/schema"
$id: scene.schema.yaml
title: pysegregate scene
description: >
  One scene: a layer of a granular mixture of height H on a chute at angle theta. Lengths are in small-particle
  diameters d, times in sqrt(d/g), stresses in m g / d^2 (small-particle mass m). Sections with a
  `model` key are closures: the named model's parameters are listed under `x-models`, and a
  parameter that the chosen model does not use is an error.
type: object
additionalProperties: false
required: [mixture]
properties:
  name:
    description: Free-form label of the scene (used in logs and file attributes).
    type: string
  schema_version:
    description: >
      Version of this schema the scene is written for. 1 (the default) is the version this
      pysegregate reads; a scene for a newer version is refused as such.
    type: integer
    minimum: 1
    maximum: 1
    default: 1
  mixture:
    description: >
      The species and how they start: a binary mixture of equal densities by size_ratio and
      f_large (the species `small`, diameter 1, and `large`), or any mixture by species; not both.
    type: object
    additionalProperties: false
    properties:
      size_ratio:
        description: Diameter ratio r = d_L / d of large to small particles (binary form).
        type: number
        minimum: 1
        maximum: 10
      f_large:
        description: Mean volume fraction of the large species among the solids (binary form).
        type: number
        exclusiveMinimum: 0
        exclusiveMaximum: 1
      species:
        description: >
          The species, two or more: names unique; diameters in d, the smallest species' diameter
          (so the smallest is 1); densities relative to the first species' material density (so
          the first is 1); fractions by solid volume, summing to 1 (within 1e-9).
        type: array
        minItems: 2
        maxItems: 16
        items:
          type: object
          additionalProperties: false
          required: [name, diameter, density, fraction]
          properties:
            name: {description: Name of the species (a coordinate value in the netCDF files)., type: string, pattern: "^[A-Za-z][A-Za-z0-9_-]*$", maxLength: 32}
            diameter: {description: Grain diameter in d (the smallest species' diameter)., type: number, exclusiveMinimum: 0, maximum: 10}
            density: {description: Material density relative to the first species'., type: number, exclusiveMinimum: 0, maximum: 100}
            fraction: {description: Mean volume fraction among the solids., type: number, exclusiveMinimum: 0, exclusiveMaximum: 1}
      initial:
        description: >
          Initial arrangement: mixed (uniform); a list of species names from the base up, each once
          (a stratified start: layer after layer); lnb (large near base) and snb (small near base),
          the binary shorthands for [large, small] and [small, large]; or, for a binary mixture, a
          list of f_L values at equally spaced heights from the base to the surface (continuum
          only; its mean must equal f_large).
        default: mixed
        oneOf:
          - enum: [lnb, snb, mixed]
          - type: array
            minItems: 2
            items: {type: number, minimum: 0, maximum: 1}
          - type: array
            minItems: 2
            items: {type: string}
  flow:
    description: The chute and the layer.
    type: object
    additionalProperties: false
    default: {}
    properties:
      angle_deg:
        description: Chute inclination theta in degrees.
        type: number
        exclusiveMinimum: 0
        exclusiveMaximum: 90
        default: 25.0
      height:
        description: Layer height H in d (continuum; the DEM reports the height it settles to).
        type: number
        exclusiveMinimum: 0
        default: 30.0
      phi:
        description: Solids volume fraction of the flowing layer (continuum model).
        type: number
        exclusiveMinimum: 0
        maximum: 0.74
        default: 0.58
  rheology:
    description: >
      Jop et al. (2006) mu(I) = mu_s + (mu_m - mu_s) / (1 + I0 / I) of the mixture, with I built on
      the local mean diameter d_mix. Defaults are PLACEHOLDERS (unverified; docs/physics.md,
      Constants); calibrate them from DEM.
    type: object
    additionalProperties: false
    default: {}
    properties:
      mu_s: {description: Static friction coefficient mu_s., type: number, exclusiveMinimum: 0, default: 0.342}
      mu_m: {description: Limiting friction coefficient mu_m > mu_s., type: number, exclusiveMinimum: 0, default: 0.557}
      I0: {description: Inertial-number scale I0., type: number, exclusiveMinimum: 0, default: 0.069}
      mu_s_large:
        description: >
          Static friction of the large grains; mu_s is then that of the small ones and mu_s(f) is
          linear in the local large fraction f (mixture rheology, pysegregate.continuum.mixture_rheology;
          this package's own form, fitted to its DEM). null = mu_s (composition-independent).
          Used by momentum quasi_steady and transient (not auto).
        type: [number, "null"]
        exclusiveMinimum: 0
        default: null
      I0_large:
        description: >
          I0 of the large grains, with I0(f) linear in f between I0 (small) and I0_large; null = I0.
          Measured with pysegregate.continuum.mixture_rheology.fit_mixture_rheology. Quasi-steady and
          transient (not auto).
        type: [number, "null"]
        exclusiveMinimum: 0
        default: null
      slip_small:
        description: >
          Basal slip velocity in sqrt(g d) with only small grains at the base; the slip is linear in the
          large fraction of the lowest cell. It moves the whole layer (u_x and the bulk velocity U), not
          the shear rate. Quasi-steady and transient (there as the Navier slip length that gives it in
          the steady flow, so the base slips only as it shears; not with momentum.slip_velocity > 0).
        type: number
        minimum: 0
        default: 0.0
      slip_large:
        description: Basal slip velocity in sqrt(g d) with only large grains at the base (see slip_small).
        type: number
        minimum: 0
        default: 0.0
  segregation:
    description: >
      Segregation velocity closure of the large species, v_seg = (1 - f_L) w(f_L). Every model gives
      no segregation for equal sizes (size_ratio = 1).
    type: object
    default: {}
    x-default-model: particle_force
    x-models:
      particle_force:
        description: >
          Tripathi et al. (2021, Phys. Rev. E 103, L031301) particle-force model, v_seg = m_L g
          cos(theta) alpha0 (1 - f_L) (1 + k f_L) / (c pi eta d_L). Only alpha0 / c matters.
        properties:
          alpha0:
            description: >
              Net upward force on a large particle over its weight, at this size ratio. null (default):
              alpha0(r) = f_g(r) / f_g(1) - 1 with the intruder force f_g(r) = (1 - 1.43 exp(-r/0.92))
              (1 + 3.55 exp(-r/2.94)) of Jing et al. (2021, J. Fluid Mech.; as used by Duan et al.
              2024), which is 0 at r = 1 and 0.150, 0.235, 0.283 at r = 1.25, 1.5, 2 (offered for
              1 <= r <= 3). Its scale relative to c is not known for this system: calibrate it. A
              value > 0 at size_ratio = 1 is refused.
            type: [number, "null"]
            minimum: 0
            default: null
          c: {description: Drag coefficient in F_d = c pi eta d v (PLACEHOLDER, Stokes value; only alpha0 / c matters)., type: number, exclusiveMinimum: 0, default: 3.0}
          k: {description: Concentration coefficient in (1 + k f_L); defaults to size_ratio., type: [number, "null"], minimum: 0, default: null}
      linear_shear:
        description: >
          Empirical segregation velocity v_seg = S gammadot (1 - f_L) with the percolation length
          S = C_S d ln(d_L / d) (Fan et al. 2014, J. Fluid Mech. 741, 252; S proportional to d ln r:
          Schlick et al. 2015, J. Fluid Mech. 765, 632). Zero at r = 1.
        properties:
          C_S:
            description: >
              Percolation-length coefficient in S = C_S d ln r; default 0.26, the value of Schlick et
              al. (2015) (read in three secondary sources citing that paper, not in its text);
              calibrate it.
            type: number
            exclusiveMinimum: 0
            default: 0.26
      asymmetric:
        description: >
          Trewhela, Ancey & Gray (2021, J. Fluid Mech. 916, A55) scaling law with the asymmetric flux
          f_L (1 - f_L) w: w = B gammadot dbar^2 / (C dbar + P / rho) (r - 1) (1 + E (r - 1) f_L),
          dbar = (1 + (r - 1) f_L) d, P the pressure (lengths in d, g = 1). Zero at r = 1.
          Defaults are the published constants as read in secondary sources citing the paper (its text
          could not be read): they come from a fluid-immersed shear cell, so B is a PLACEHOLDER for dry
          grains; calibrate it.
        properties:
          B: {description: Scaling constant of the segregation velocity (published 0.3744)., type: number, exclusiveMinimum: 0, default: 0.3744}
          C: {description: Pressure offset in C dbar + P / rho (published 0.2712)., type: number, minimum: 0, default: 0.2712}
          E: {description: Asymmetry coefficient (published 2.0957)., type: number, minimum: 0, default: 2.0957}
      constant:
        description: >
          Gray & Thornton (2005), v_seg = q (1 - f_L) with constant q in sqrt(g d) (binary; q must be
          0 at size_ratio = 1); or, for any mixture, a drift velocity w_i per species, the flux of
          species i relative to the mixture being f_i (w_i - sum_j f_j w_j) (Gray & Ancey 2011).
          Give q or velocity.
        x-one-of: [q, velocity]
        properties:
          q: {description: Percolation velocity scale q (binary mixtures)., type: [number, "null"], minimum: 0, default: null}
          velocity:
            description: Drift velocity w_i in sqrt(g d) of every species, by name (only differences matter).
            type: [object, "null"]
            additionalProperties: {type: number}
            default: null
  diffusion:
    description: Diffusivity closure.
    type: object
    default: {}
    x-default-model: shear_rate
    x-models:
      shear_rate:
        description: >
          D = b gammadot d_mix^2 (Sahu et al. 2023). Default b is a PLACEHOLDER; calibrate it (the
          same form with b = 0.042, Utter & Behringer 2004, or 0.108, Trewhela et al. 2021, is used
          with the empirical closures).
        properties:
          b: {description: Dimensionless diffusivity coefficient b., type: number, exclusiveMinimum: 0, default: 0.04}
      constant:
        description: Constant diffusivity D in d sqrt(g d).
        required: [D]
        properties:
          D: {description: Diffusivity D., type: number, exclusiveMinimum: 0}
  momentum:
    description: How the velocity field is obtained.
    type: object
    default: {}
    x-default-model: quasi_steady
    x-models:
      quasi_steady:
        description: Steady, fully developed stresses at every instant (the paper's model).
        properties: {}
      transient:
        description: >
          1-D transient momentum balance du/dt = g sin(theta) + (1/(phi rho)) d tau/dy with
          tau = mu(I) P sign(gammadot), I on the local d_mix, hydrostatic P, coupled both ways with
          the segregation equation (pysegregate.continuum.momentum). Needs a steady flowing angle
          only for slip_velocity > 0 or the mixture rheology (rheology.mu_s_large, ...); outside
          the flowing range it warns and reports whether the layer stopped or accelerated.
        properties: &transient_properties
          initial_velocity:
            description: >
              Velocity at the tilt: rest, or a list of u values in sqrt(g d) at equally spaced
              heights from the base to the surface (interpolated to the cells).
            default: rest
            oneOf:
              - enum: [rest]
              - type: array
                minItems: 2
                items: {type: number}
          slip_velocity:
            description: >
              Steady basal slip velocity u_b in sqrt(g d) (for example measured in the DEM); 0 is no
              slip. It enters as the Navier slip length u_b / gammadot_base of the steady flow, so the
              base speeds up with the layer from rest.
            type: number
            minimum: 0
            default: 0.0
          shear_rate_floor:
            description: >
              Regularisation eps in sqrt(g/d): |gammadot| is replaced by sqrt(gammadot^2 + eps^2)
              in I and in the sign of tau (a layer below the flowing range creeps at about eps).
            type: number
            exclusiveMinimum: 0
            maximum: 0.01
            default: 1.0e-4
      dem:
        description: >
          The DEM's own kinematics: the segregation equation driven by the measured shear rate,
          shear stress (eta = |tau| / gammadot) and pressure of reduced DEM fields (made with
          dem.stress true), smoothed, interpolated linearly in height onto the solver's faces and
          in time between frames, and floored (pysegregate.continuum.kinematics). Separates the
          closure's error from the kinematics'. continuum.t_end must not exceed the fields' last time;
          stop_at_steady is not used.
        required: [fields]
        properties:
          fields:
            description: Reduced DEM fields netCDF file (pysegregate reduce) with shear_rate, pressure, shear_stress.
            type: string
            minLength: 1
          time_window:
            description: >
              Full width W in sqrt(d/g) of the centred running mean in time (frames within t +- W/2);
              0 for none. Default from the noise of the 8 x 8 x 10 d boxes (benchmarks/kinematics_vs_dem.py).
            type: number
            minimum: 0
            default: 50.0
          height_smoothing:
            description: Standard deviation in d of the Gaussian smoothing in height; 0 for none.
            type: number
            minimum: 0
            default: 1.0
          shear_rate_floor:
            description: Lower bound of the shear rate at the faces, in sqrt(g/d) (keeps D > 0 and eta finite).
            type: number
            exclusiveMinimum: 0
            default: 1.0e-3
          stress_floor:
            description: Lower bound of |tau| and P at the faces, in m g / d^2 (keeps eta > 0 near the free surface).
            type: number
            exclusiveMinimum: 0
            default: 1.0e-3
          dilation:
            description: >
              Follow the DEM layer's dilation: read the model height as a solids-mass coordinate, sample
              the kinematics and report y_com at the DEM heights holding the same fraction of the
              solids (from the DEM phi(y, t)).
            type: boolean
            default: false
      auto:
        description: >
          Choose quasi_steady or transient from the ratio R = t_u / t_seg of the velocity relaxation
          time to the segregation time, both estimated from the scene; quasi_steady is used when the
          measured error bound of y_com_L (AUTO_SLOPE R, benchmarks/momentum_auto.py) is within tolerance.
          The transient parameters apply if transient is chosen.
        properties:
          <<: *transient_properties
          tolerance:
            description: >
              Accepted largest difference of y_com_L between the quasi-steady and the transient model,
              as a fraction of the layer height H.
            type: number
            exclusiveMinimum: 0
            maximum: 0.5
            default: 0.01
  continuum:
    description: Numerical settings of the continuum solver.
    type: object
    additionalProperties: false
    default: {}
    properties:
      cells:
        description: Number of finite-volume cells across the layer (minimum 4).
        type: integer
        minimum: 4
        maximum: 100000
        default: 200
      t_end:
        description: End time in sqrt(d/g).
        type: number
        exclusiveMinimum: 0
        default: 20000.0
      n_out:
        description: Number of equally spaced output times from 0 to t_end (ignored if output_times is given).
        type: integer
        minimum: 2
        default: 101
      output_times:
        description: Explicit increasing output times in sqrt(d/g), each in [0, t_end].
        type: [array, "null"]
        items: {type: number, minimum: 0}
        default: null
      rtol:
        description: >
          Relative tolerance of the time integration error control (local error of every cell,
          max norm, TR-BDF2 embedded estimate).
        type: number
        exclusiveMinimum: 0
        maximum: 0.1
        default: 1.0e-4
      atol:
        description: Absolute tolerance on f_L of the time integration error control.
        type: number
        exclusiveMinimum: 0
        maximum: 0.1
        default: 1.0e-6
      stop_at_steady:
        description: >
          Stop early once max over cells of |df_L/dt| * t_ref falls below steady_tol, with
          t_ref = 1 / max(w / H, D / H^2) over the interior faces at the initial composition
          (w = v_seg / (1 - f_L) the segregation mobility, D the diffusivity: the faster of the
          segregation and diffusion times). The output then ends at the first output time at or
          after that moment (attribute steady_time).
        type: boolean
        default: false
      steady_tol:
        description: Threshold of the steady-state criterion (see stop_at_steady).
        type: number
        exclusiveMinimum: 0
        default: 1.0e-6
      max_steps:
        description: >
          Largest number of accepted time steps; a solve that would need more stops with an error
          naming this setting. A run that reaches a steady state (max |df_L/dt| t_ref <
          steady_tol, see stop_at_steady) while its steps can no longer grow (round-off) ends
          there by itself, whatever t_end, with that state at the remaining output times
          (attribute steady_time).
        type: integer
        minimum: 1
        default: 100000
      backend:
        description: >
          Implementation of the (quasi-steady) segregation solver. numpy is the readable
          reference path; numba is the compiled fast path (same algorithm and steps, results
          equal to round-off; built-in closures and flow models only, SceneError otherwise);
          auto uses numba when it supports the scene and numpy otherwise. The path that ran is
          the output attribute backend. The transient-momentum (coupled) solver always uses numpy.
        type: string
        enum: [auto, numpy, numba]
        default: auto
  dem:
    $ref: dem.schema.yaml
  reduce:
    $ref: reduce.schema.yaml
