$schema: "https://json-schema.org/draft/2020-12/schema"
description: auginsert workflow configuration (config/config.yaml)
type: object
additionalProperties: false
required: [scale, env, variations]
properties:
  scale:
    description: size preset of every stage
    enum: [smoke, laptop, paper]
  env:
    type: object
    additionalProperties: false
    required: [seed, demonstrator_episodes]
    properties:
      seed: {type: integer, minimum: 0}
      demonstrator_episodes:
        type: object
        additionalProperties: false
        required: [smoke, laptop, paper]
        properties:
          smoke: {type: integer, minimum: 1}
          laptop: {type: integer, minimum: 1}
          paper: {type: integer, minimum: 1}
  variations:
    type: object
    additionalProperties: false
    required: [factors, train_sets]
    properties:
      factors:
        type: object
        additionalProperties:
          type: object
          additionalProperties: false
          required: [disjoint, train, eval]
          properties:
            disjoint: {type: boolean}
            train: {$ref: "#/$defs/instances"}
            eval: {$ref: "#/$defs/instances"}
      train_sets:
        type: object
        additionalProperties:
          type: array
          items: {type: string}
$defs:
  instances:
    description: variation entries; each kind's own parameters are checked by auginsert.variations
    type: array
    items:
      type: object
      required: [type]
      properties:
        type: {type: string}
        name: {type: string}
