$schema: "https://json-schema.org/draft/2020-12/schema"
description: auginsert workflow configuration (config/config.yaml)
type: object
additionalProperties: false
required: [scale, scales, env, demos, augment, variations]
properties:
  scale:
    description: size preset of every stage
    enum: [smoke, laptop, paper]
  scales:
    type: object
    additionalProperties: false
    required: [smoke, laptop, paper]
    properties:
      smoke: {$ref: "#/$defs/scale"}
      laptop: {$ref: "#/$defs/scale"}
      paper: {$ref: "#/$defs/scale"}
  env:
    type: object
    additionalProperties: false
    required: [seed]
    properties:
      seed: {type: integer, minimum: 0}
  demos:
    type: object
    additionalProperties: false
    required: [source, seed]
    properties:
      source: {enum: [scripted, import]}
      import_path: {type: [string, "null"]}
      seed: {type: integer, minimum: 0}
  augment:
    type: object
    additionalProperties: false
    required: [seed, max_attempts_factor, train_sets]
    properties:
      seed: {type: integer, minimum: 0}
      max_attempts_factor: {type: number, minimum: 1.0}
      train_sets: {type: array, items: {type: string}, minItems: 1}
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
  scale:
    type: object
    additionalProperties: false
    required: [demonstrator_episodes, n_train_demos, n_valid_demos, copies, shards]
    properties:
      demonstrator_episodes: {type: integer, minimum: 1}
      n_train_demos: {type: integer, minimum: 1}
      n_valid_demos: {type: integer, minimum: 0}
      copies: {type: integer, minimum: 0}
      shards: {type: integer, minimum: 1}
  instances:
    description: variation entries; each kind's own parameters are checked by auginsert.variations
    type: array
    items:
      type: object
      required: [type]
      properties:
        type: {type: string}
        name: {type: string}
