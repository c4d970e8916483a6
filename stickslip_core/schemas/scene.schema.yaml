# JSON Schema (draft 2020-12), written in YAML, of a stickslip scene file.
#
# A scene is the unit users write: one system, its fixed parameters and initial condition,
# the swept parameters, how each grid point starts (mode), what to compute (needs) and the
# numerical settings. `stickslip sweep SCENE --chunk K/N` computes a deterministic slice of its
# grid, `stickslip merge` joins the chunks into one atlas (netCDF4/HDF5).
#
# Shared by the library (stickslip_core.scene.load_scene) and the Snakemake workflow: load scene
# files with stickslip_core.scene.load_scene (or its `yaml_load`), which reads `1e-8` as a
# number (plain YAML 1.1 loaders read it as a string) and refuses duplicate keys.
# Checks that need the system (parameter and state names, parameter ranges, the section's
# state) are done in Python after this schema; every error names the field and what is allowed.
# Keys starting with `x-` are annotations for those error messages (ignored by validators).
$schema: "https://json-schema.org/draft/2020-12/schema"
title: stickslip scene
description: >-
  A parameter sweep of one system. Example (a one-parameter bifurcation diagram with
  continuation up and down):
  {name: fig12b, system: stickslip, params: {xi1: 0.1, gamma: 2.03, beta: 21, v0: 0.2},
  x0: {y1: -0.1, y2: 0.2}, sweep: [{param: xi2, linspace: [1.1, 1.3, 201]}], mode: follow,
  follow: {axis: xi2, direction: both}, needs: [poincare, lambda_max, regime],
  settings: {transient: 500, time: 2000}}.
type: object
additionalProperties: false
required: [sweep]
properties:
  name:
    description: >-
      Short name, used in file names and the atlas title (default: the scene file's stem).
    type: string
    pattern: "^[A-Za-z0-9_.+-]+$"
    x-allowed: "letters, digits, _ . + -"
  title:
    description: Human-readable title, written to the atlas's `title` attribute.
    type: string
  description:
    description: Free text, kept with the scene in the atlas.
    type: string
  system:
    description: >-
      System name from the registry (stickslip_core.systems.REGISTRY: stickslip, lorenz,
      hyperrossler, ...), an installed plugin's entry point name, or a plugin's module path
      package.module:ATTRIBUTE (docs/systems.md; `stickslip systems` lists them); checked in Python.
    type: string
    default: stickslip
  params:
    description: >-
      Fixed parameters by name (stickslip: xi1 xi2 alpha0 alpha1 alpha2 beta beta1 beta2 gamma
      v0 eps); the others take the system's defaults. A swept parameter must not appear here.
    type: object
    additionalProperties:
      type: number
    x-allowed: "a mapping NAME: number"
    default: {}
  x0:
    description: >-
      Initial state: a list of all state values in order (stickslip: y1 y1dot y2 y2dot), or a
      mapping STATE: value in which states not named are 0. Default: the system's. In mode
      follow it starts each continuation line only.
    oneOf:
      - type: array
        items: {type: number}
      - type: object
        additionalProperties: {type: number}
    x-allowed: "a list of numbers (one per state) or a mapping STATE: number"
  sweep:
    description: >-
      The swept parameters (param) or initial states (state), one entry per grid axis, in the
      order of the atlas's dimensions (1-D and 2-D grids are usual; any number of axes is
      accepted). The grid is their
      Cartesian product. Values along every axis are strictly increasing.
    type: array
    minItems: 1
    items:
      $ref: "#/$defs/axis"
  mode:
    description: >-
      fixed: every grid point starts from x0. follow: continuation along one axis
      (`follow.axis`), each point starting from the final state of the previous point of its
      line; a line starts from x0 (and restarts from x0 after a point that did not end with
      status ok). Follow-mode atlases carry a `branch` dimension (up, down).
    enum: [fixed, follow]
    default: fixed
  follow:
    description: >-
      Continuation settings, only with mode follow.
    type: object
    additionalProperties: false
    properties:
      axis:
        description: The swept parameter to continue along (default the first swept axis).
        type: string
      direction:
        description: >-
          up: increasing values; down: decreasing; both: one line each way (branches up and
          down, to show hysteresis).
        enum: [up, down, both]
        default: up
  needs:
    description: >-
      What to compute and store. poincare: the section points (NaN-padded to
      settings.max_poincare); lambda_max: the largest Lyapunov exponent with its standard
      error (one tangent vector); spectrum: all exponents, or {spectrum: M} for the M largest;
      stick_fraction: the fraction of time each mass sticks; regime: the regime of every point,
      from its exponents and section points (needs at least one exponent). Tangent vectors are
      integrated only when lambda_max, spectrum or regime ask for them. The regime, period,
      section-crossing count, final state, cost and status of a point are always stored.
    type: array
    items:
      anyOf:
        - enum: [poincare, lambda_max, spectrum, stick_fraction, regime]
        - type: object
          additionalProperties: false
          required: [spectrum]
          properties:
            spectrum: {type: integer, minimum: 1}
      x-allowed: "poincare, lambda_max, spectrum, {spectrum: M} with M >= 1, stick_fraction, regime"
    default: [regime, lambda_max, poincare, stick_fraction]
  settings:
    description: >-
      Numerical settings of every point (stickslip_core.settings.Settings; the same names as
      `stickslip point --set`). `exponents` is not set here: needs decides it.
    type: object
    additionalProperties: false
    default: {}
    properties:
      method:
        description: >-
          auto (the stiff solver where the smoothed law is stiff, else dp5), dp5, dop853, rk4 (fixed
          step h), paper (RK4 with the paper's step rule), ros34pw2, rodas5p, switch (dp5 or rodas5p,
          chosen per step by a stiffness test), exact
          (event-driven model only).
        enum: [auto, dp5, dop853, rk4, paper, ros34pw2, rodas5p, switch, exact]
        default: auto
      rtol: {description: Relative tolerance (0 < rtol < 1)., type: number, exclusiveMinimum: 0, exclusiveMaximum: 1, default: 1.0e-8}
      atol: {description: Absolute tolerance., type: number, exclusiveMinimum: 0, default: 1.0e-10}
      h: {description: "Fixed step of rk4 (first step of the adaptive methods).", type: number, exclusiveMinimum: 0, default: 1.0e-4}
      h_max: {description: Largest step (keeps sections and stick times resolved)., type: number, exclusiveMinimum: 0, default: 0.1}
      transient: {description: Time discarded first., type: number, minimum: 0, default: 500.0}
      time: {description: Averaging and recording time after the transient (the most when target_stderr stops earlier)., type: number, exclusiveMinimum: 0, default: 2000.0}
      exponents:
        description: Not a scene setting; needs decides the number of tangent vectors.
        not: {}
        x-problem: "is set by needs, not in settings"
        x-allowed: "needs: lambda_max, regime (1 exponent), spectrum or {spectrum: M}"
      section: {description: "Poincare section NAME=VALUE[:DIR], DIR + (upward), - (downward) or both; period counts its crossings. Empty: the system's default (stickslip y1dot=0:-, lorenz z=25:-), which the normalized scene then names explicitly.", type: string, default: ""}
      tangent_in_error: {description: Keep the tangent vectors inside the step-size error control., type: boolean, default: true}
      tangent_tol_factor: {description: "The tangent vectors' tolerance in the error control, as a multiple of rtol (their atol is max(atol, rtol x factor)).", type: number, exclusiveMinimum: 0, default: 10.0}
      escape_norm: {description: "max |x_i| beyond which the orbit counts as escaped.", type: number, exclusiveMinimum: 0, default: 10000.0}
      max_steps: {description: Step limit per point (status max_steps beyond)., type: integer, minimum: 1, default: 500000000}
      max_poincare: {description: Section points stored per point (the atlas's crossing dimension; all are counted)., type: integer, minimum: 1, default: 4096}
      stick_threshold: {description: "A mass sticks while |w| < stick_threshold / eps.", type: number, exclusiveMinimum: 0, default: 10.0}
      n_history: {description: Segments of the averaging time (history and batch means); a multiple of n_batches., type: integer, minimum: 1, default: 100}
      n_batches: {description: Batches for the standard error (batch means)., type: integer, minimum: 2, default: 10}
      target_stderr: {description: "> 0: stop averaging once the standard error of lambda1 reaches it (needs exponents).", type: number, minimum: 0, default: 0.0}
      max_time: {description: "> time: the most averaging time; the regime rule is asked at the end of time and at every doubling up to max_time, and the averaging stops once the regime is decided (docs/regimes.md). 0: time alone.", type: number, minimum: 0, default: 0.0}
      confidence: {description: "Confidence of each regime decision on the exponents (two-sided, Student's t with n_batches - 1 degrees of freedom).", type: number, minimum: 0.5, exclusiveMaximum: 1, default: 0.999}
      lambda_floor: {description: "Resolution floor: chaos needs lambda1's lower confidence bound above it; below, a point stays undetermined.", type: number, minimum: 0, default: 0.001}
      lambda_precision: {description: "> 0: a point decided chaotic averages on (doubling, up to max_time) until the confidence half-width of lambda1 is at most this fraction of lambda1; 0: it stops once decided.", type: number, minimum: 0, exclusiveMaximum: 1, default: 0.0}
      stop_when_periodic: {description: "Stop once the section points repeat; only for scenes whose needs integrate no tangent vectors (bifurcation diagrams).", type: boolean, default: false}
      max_period: {description: Largest period (in section crossings) looked for., type: integer, minimum: 1, default: 64}
      max_wall: {description: "> 0: wall-clock limit per point in seconds (status max_wall beyond; makes results depend on the machine).", type: number, minimum: 0, default: 0.0}
$defs:
  axis:
    description: >-
      One swept parameter (or initial state) and its values, given by exactly one of linspace [start, stop, num]
      (numpy.linspace, both ends included), logspace [start, stop, num] (geometric spacing
      between the parameter values start and stop, both > 0, both included; numpy.geomspace:
      start and stop are values, not exponents) or values [v1, v2, ...].
    type: object
    additionalProperties: false
    properties:
      param:
        description: Parameter name of the system.
        type: string
      state:
        description: >-
          A component of the initial state (stickslip: y1 y1dot y2 y2dot), swept with the others
          at x0 (mode fixed): a basin of attraction over the swept states.
        type: string
      linspace:
        type: array
        prefixItems: [{type: number}, {type: number}, {type: integer, minimum: 1}]
        minItems: 3
        maxItems: 3
        x-allowed: "[start, stop, num] with start < stop and num >= 1"
      logspace:
        type: array
        prefixItems: [{type: number, exclusiveMinimum: 0}, {type: number, exclusiveMinimum: 0}, {type: integer, minimum: 1}]
        minItems: 3
        maxItems: 3
        x-allowed: "[start, stop, num] with 0 < start < stop and num >= 1"
      values:
        type: array
        minItems: 1
        items: {type: number}
        x-allowed: "a non-empty list of strictly increasing numbers"
    anyOf:
      - required: [param]
      - required: [state]
    oneOf:
      - required: [linspace]
      - required: [logspace]
      - required: [values]
    x-problem: "needs exactly one of linspace, logspace, values"
    x-allowed: "linspace: [start, stop, num], logspace: [start, stop, num], values: [...]"
