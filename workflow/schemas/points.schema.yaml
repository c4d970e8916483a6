# JSON Schema (draft 2020-12), in YAML, of the points file (config/scenes/points.yaml): the
# paper's point figures, each one parameter point computed by `stickslip point` with its
# figures (time history, phase portraits, Poincare map, exponents' convergence). The fields
# are the scene schema's (stickslip_core/schemas/scene.schema.yaml), referenced, not copied.
$schema: "https://json-schema.org/draft/2020-12/schema"
title: stickslip point figures
type: object
propertyNames:
  type: string
  pattern: "^[A-Za-z0-9_+-]+$"
additionalProperties:
  type: object
  additionalProperties: false
  required: [params, x0]
  properties:
    title:
      description: What the paper's figure shows (caption, in short).
      type: string
    note:
      description: Where the caption is ambiguous or differs from what we compute, and why.
      type: string
    system:
      $ref: "../../stickslip_core/schemas/scene.schema.yaml#/properties/system"
    params:
      $ref: "../../stickslip_core/schemas/scene.schema.yaml#/properties/params"
    x0:
      $ref: "../../stickslip_core/schemas/scene.schema.yaml#/properties/x0"
    exponents:
      description: >-
        Lyapunov exponents to compute (default all, the paper's spectra); at least one, for the
        exponents' convergence figure.
      type: integer
      minimum: 1
    settings:
      $ref: "../../stickslip_core/schemas/scene.schema.yaml#/properties/settings"
