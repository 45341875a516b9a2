$schema: "https://json-schema.org/draft/2020-12/schema"
description: auginsert workflow configuration (config/config.yaml)
type: object
additionalProperties: false
required: [scale, env]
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
