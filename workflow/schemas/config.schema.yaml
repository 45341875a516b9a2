$schema: "https://json-schema.org/draft/2020-12/schema"
description: auginsert workflow configuration (config/config.yaml)
type: object
additionalProperties: false
required: [scale, scales, env, demos, augment, train, evaluate, experiments, variations, benchmark]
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
      source: {enum: [keyboard, scripted, import]}
      import_path: {type: [string, "null"]}
      labels: {enum: [key, eef_delta]}
      seed: {type: integer, minimum: 0}
  augment:
    type: object
    additionalProperties: false
    required: [seed, max_attempts_factor]
    properties:
      seed: {type: integer, minimum: 0}
      max_attempts_factor: {type: number, minimum: 1.0}
  train:
    type: object
    additionalProperties: false
    required: [model, rollout_seed, rollout_envs, rollout_workers, precision, device, threads, normalize, ft_std,
               stop_when_perfect]
    properties:
      model: {type: object, required: [type]}
      heads:
        description: policy heads besides train.model, by model type; each entry holds its own fields
        type: object
        additionalProperties: {type: object}
      rollout_seed: {type: integer, minimum: 0}
      rollout_envs: {type: integer, minimum: 1}
      rollout_workers: {type: integer, minimum: 0}
      precision: {enum: [auto, bf16, fp32]}
      device: {enum: [auto, cpu, cuda]}
      threads: {type: integer, minimum: 1}
      normalize: {type: boolean}
      ft_std: {enum: [channel, quantity]}
      input_scaling: {enum: [ours, authors]}
      stop_when_perfect: {type: boolean}
  evaluate:
    type: object
    additionalProperties: false
    required: [seed, envs, workers, threads, precision, device, videos, job]
    properties:
      seed: {type: integer, minimum: 0}
      job: {enum: [model, condition]}
      envs: {type: integer, minimum: 1}
      workers: {type: integer, minimum: 0}
      threads: {type: integer, minimum: 1}
      precision: {enum: [auto, bf16, fp32]}
      device: {enum: [auto, cpu, cuda]}
      videos: {type: integer, minimum: 0}
      video_every: {type: integer, minimum: 1}
  experiments:
    type: object
    minProperties: 1
    propertyNames: {pattern: "^[a-z][a-z0-9_]*$"}
    additionalProperties: {$ref: "#/$defs/experiment"}
  benchmark:
    type: object
    additionalProperties: false
    required: [in_all, policies, beside]
    properties:
      in_all: {type: boolean}
      policies:
        type: object
        propertyNames: {pattern: "^[a-z][a-z0-9_]*$"}
        additionalProperties:
          type: object
          additionalProperties: false
          oneOf: [{required: [factory]}, {required: [command]}]
          properties:
            factory: {type: string, pattern: "^[A-Za-z_][A-Za-z0-9_.]*:[A-Za-z_][A-Za-z0-9_.]*$"}
            command:
              description: instead of factory, a shell command serving the policy from its own process and
                environment (auginsert/benchmark/policy_server.py)
              type: string
              minLength: 1
            kwargs: {type: object}
            modalities: {type: string}
            privileged: {type: boolean}
            train:
              description: a trainer of someone else's code the workflow runs first (its checkpoint goes to
                the factory as checkpoint)
              type: object
              additionalProperties: false
              required: [trainer, train_set]
              properties:
                trainer: {type: string, pattern: "^[A-Za-z_][A-Za-z0-9_.]*:[A-Za-z_][A-Za-z0-9_.]*$"}
                train_set: {type: string}
                kwargs: {type: object}
      beside:
        type: object
        additionalProperties: false
        required: [experiment]
        properties:
          experiment: {type: string}
          train_sets: {$ref: "#/$defs/names"}
          modalities: {$ref: "#/$defs/names"}
  export:
    description: opt-in exports (target lerobot); not part of all
    type: object
    additionalProperties: false
    default: {lerobot: {python: .venv-lerobot/bin/python, train_sets: [base]}}
    properties:
      lerobot:
        type: object
        additionalProperties: false
        required: [python, train_sets]
        properties:
          python: {type: string, minLength: 1}
          train_sets: {$ref: "#/$defs/names"}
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
    required: [demonstrator_episodes, n_train_demos, n_valid_demos, copies, shards, train_steps, batch_size,
               eval_every, rollout_episodes, train_seeds, eval_episodes, model, experiments, lr, runtime_min]
    properties:
      train_steps: {type: integer, minimum: 1}
      batch_size: {type: integer, minimum: 1}
      lr: {type: number, exclusiveMinimum: 0}
      eval_every: {type: integer, minimum: 1}
      rollout_episodes: {type: integer, minimum: 1}
      train_seeds: {type: array, items: {type: integer, minimum: 0}, minItems: 1}
      model: {type: object}
      heads:
        description: per-head fields over train.heads.<head> at this scale
        type: object
        additionalProperties:
          type: object
          properties:
            budget:
              description: this head's training budget at this scale (default the scale's)
              type: object
              additionalProperties: false
              properties:
                train_steps: {type: integer, minimum: 1}
                eval_every: {type: integer, minimum: 1}
      eval_episodes: {type: integer, minimum: 1}
      runtime_min:
        description: wall time in minutes one job of the stage may take on a cluster (Slurm sbatch -t)
        type: object
        additionalProperties: false
        required: [train, evaluate]
        properties:
          train: {type: integer, minimum: 1}
          evaluate: {type: integer, minimum: 1}
      experiments:
        description: per-experiment overrides of the experiments section's fields
        type: object
        additionalProperties:
          type: object
          additionalProperties: false
          properties:
            train_sets: {$ref: "#/$defs/narrowed_names"}
            k: {$ref: "#/$defs/ks"}
            modalities: {$ref: "#/$defs/narrowed_names"}
            conditions: {$ref: "#/$defs/narrowed_names"}
            heads: {$ref: "#/$defs/narrowed_names"}
            in_all: {type: boolean}
            seeds:
              description: >-
                this experiment's seeds at this scale (default train_seeds): a list for every member,
                or {default: [...], <train_set>/k<k>/<modalities>: [...]} for seeds by member
              oneOf:
                - {$ref: "#/$defs/seed_list"}
                - type: object
                  required: [default]
                  additionalProperties: {$ref: "#/$defs/seed_list"}
      demonstrator_episodes: {type: integer, minimum: 1}
      n_train_demos: {type: integer, minimum: 1}
      n_valid_demos: {type: integer, minimum: 0}
      copies: {type: integer, minimum: 0}
      shards: {type: integer, minimum: 1}
  names: {type: array, items: {type: string}, minItems: 1, uniqueItems: true}
  seed_list: {type: array, items: {type: integer, minimum: 0}, minItems: 1}
  narrowed_names:
    description: "a list replacing the experiment's, or {without: [names]}: the experiment's list less these"
    oneOf:
      - {$ref: "#/$defs/names"}
      - type: object
        additionalProperties: false
        required: [without]
        properties:
          without: {$ref: "#/$defs/names"}
  ks: {type: array, items: {type: integer, minimum: 0}, minItems: 1, uniqueItems: true}
  modalities:  # the settings are those of auginsert.modalities, checked by experiments.resolve at snakemake -n
    type: array
    items: {type: string}
    minItems: 1
    uniqueItems: true
  experiment:
    type: object
    additionalProperties: false
    required: [title, caption, train_sets, k, modalities, plot]
    properties:
      title: {type: string}
      caption: {type: string}
      train_sets: {$ref: "#/$defs/names"}
      k: {$ref: "#/$defs/ks"}
      modalities: {$ref: "#/$defs/modalities"}
      conditions: {$ref: "#/$defs/names", description: "default: every evaluation condition"}
      heads: {$ref: "#/$defs/names", description: "model types: train.model's and entries of train.heads"}
      in_all: {type: boolean, description: "part of the all target (default true)"}
      plot:
        type: object
        additionalProperties: false
        properties:
          x: {enum: [condition, k, train_set, modalities, head]}
          y: {enum: [success, pct_change, limit_failure, peak_force, success_steps]}
          hue: {enum: [condition, k, train_set, modalities, head, null]}
          col: {enum: [condition, k, train_set, modalities, head, null]}
          kind: {enum: [bar, line]}
          more_y:
            type: array
            items: {enum: [success, pct_change, limit_failure, peak_force, success_steps]}
  instances:
    description: variation entries; each kind's own parameters are checked by auginsert.variations
    type: array
    items:
      type: object
      required: [type]
      properties:
        type: {type: string}
        name: {type: string}
