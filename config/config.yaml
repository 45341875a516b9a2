# auginsert workflow configuration. The only file a user edits; validated against
# workflow/schemas/config.schema.yaml when the workflow loads (a typo fails `snakemake -n`).

# Size of every stage: smoke (whole DAG in minutes, CI), laptop (default, < 2 h on 2 cores),
# paper (the paper's hyperparameters, for a cluster). Override: snakemake --config scale=smoke
scale: laptop

# What each scale sets. Stage sections below hold the settings that do not change with scale.
scales:
  smoke:
    demonstrator_episodes: 10   # episodes of the scripted-demonstrator check (results/env)
    n_train_demos: 2            # demonstrations for training (paper: 50) ...
    n_valid_demos: 1            # ... and for validation (paper: 7)
    copies: 1                   # augmented replays stored per demo, T (paper: 12)
    shards: 2                   # parallel augment jobs per training set
    train_steps: 20             # gradient steps per training run (paper: 25,000)
    batch_size: 16              # (paper: 128)
    lr: 1.0e-4                  # AdamW learning rate, constant (paper: 1e-4)
    eval_every: 10              # steps between checkpoint-selection rollout rounds (paper: 1,250)
    rollout_episodes: 2         # rollouts per round (paper: 50)
    train_seeds: [0]            # seeds per configuration (paper: 2024-2029)
    eval_episodes: 2            # held-out rollouts per (model, condition) (paper: 50)
    runtime_min: {train: 30, evaluate: 30}  # wall time a job may take on a cluster (Slurm: sbatch -t)
    model: {dim: 64, heads: 4, latents: 4, latent_depth: 2, head_hidden: [32, 8, 64, 32], actor_hidden: [64, 64]}
    experiments:                # fewer models, every figure ({without: [...]}: the experiment's list
                                # less these, so what a user adds to an experiment runs here too)
      train_sets: {train_sets: {without: [noise, visual_noise, base_visual_noise]}, k: [1]}
      augmentations: {k: [0, 1]}
      modality_ablation: {train_sets: {without: [base]}, k: [1], modalities: {without: [no_vision, no_prop, vision_only]}}
      policy_heads: {train_sets: {without: [base]}, k: [1]}  # every head of train.heads through the whole DAG
  laptop:                       # every figure on 2 cores (docs/measurements/laptop_avx2/README.md: choices, time)
    demonstrator_episodes: 100
    n_train_demos: 50           # the paper's demo count (20 + 4 overfit: laptop_amx_2026-12.md); augment
    n_valid_demos: 7            # is cheap (~45 s per shard of 57 demos x 7 replays)
    copies: 6
    shards: 2
    train_steps: 1500           # the default run 1 h 35 cold on 2 AVX2 cores (3000: ~2 h 15, 2000:
                                # ~2 h 06, both over the 2 h target): demo_sources.md, sections 7-8
    batch_size: 64
    lr: 1.0e-4
    eval_every: 1000            # rounds at 1000 and 1500 (20 rollouts: 20-40 s of one core; rounds every
                                # 500 steps select an earlier, weaker checkpoint: laptop_avx2.md)
    rollout_episodes: 20
    train_seeds: [0, 1, 2]      # the seeds of a model no finding needs more of; the experiments below
                                # give the two models the separated findings compare six (power.md)
    eval_episodes: 20
    runtime_min: {train: 180, evaluate: 60}  # a training <= 10 min, a head ~30 at its budget, an evaluation ~3
    heads:                      # each head's budget from its learning curve (heads_keyboard.md)
      perceiver_diffusion: {budget: {train_steps: 2000}}  # with obs_horizon 2 (1.49x a step): the cost
                                # of 3000 at obs_horizon 1; selection 0.37 at 2000, 0.40 at 3000
      # instead: perceiver_diffusion: {budget: {train_steps: 3000}}  # policy_heads ~3 h 10 fp32 (projected)
    model: {dim: 192, latent_depth: 2}  # the paper's Perceiver-IO at width 192 with 2 latent blocks:
                                # 5x its training samples/s on an AVX2 core, base k6 held-out
                                # success on par after 3000 x 64 (docs/measurements/laptop_avx2/README.md)
    experiments:                # 31 trainings, 31 evaluation jobs: the design of docs/measurements/power/README.md
                                # (`scripts/power.py`): none/k0/full and base/k6/full, which findings 1-4
                                # separate, 6 seeds (a t-interval over seeds: t 2.57); the others 3
                                # (t 4.30), No Touch 2 (no finding it decides holds yet: issue 50)
      canonical: {seeds: [0, 1, 2, 3, 4, 5]}
      train_sets:
        train_sets: {without: [visual_noise, base_visual_noise]}
        seeds: {default: [0, 1, 2], none/k0/full: [0, 1, 2, 3, 4, 5], base/k6/full: [0, 1, 2, 3, 4, 5]}
      augmentations: {k: [0, 3, 6], seeds: {default: [0, 1, 2, 3, 4, 5], base/k3/full: [0, 1, 2]}}
      modality_ablation:        # ... and of Fig. 6
        modalities: {without: [no_prop, vision_only]}
        seeds: {default: [0, 1, 2], none/k0/full: [0, 1, 2, 3, 4, 5], base/k6/full: [0, 1, 2, 3, 4, 5],
                none/k0/no_touch: [0, 1], base/k6/no_touch: [0, 1]}
      policy_heads: {in_all: false, seeds: [0, 1, 2]}  # its own target, `snakemake --cores 2 policy_heads`:
                                # 12 head trainings after the default run (its BC-MLP seeds 0-2):
                                # seeds 0, 1 1 h 33 min on 2 AVX2 cores (Zen 3, fp32); all three
                                # ~2 h 30 there, projected from those jobs (heads_keyboard.md)
  paper:
    demonstrator_episodes: 100
    n_train_demos: 50
    n_valid_demos: 7
    copies: 12
    shards: 8
    train_steps: 25000
    batch_size: 128
    lr: 1.0e-4
    eval_every: 1250
    rollout_episodes: 50
    train_seeds: [2024, 2025, 2026, 2027, 2028, 2029]
    eval_episodes: 50
    runtime_min: {train: 720, evaluate: 120}  # 25,000 steps + 20 rounds of 50 CPU rollouts: 12 h
    model: {}
    experiments: {}

env:
  # Base seed of the environment checks (initial conditions and demonstrator behaviour).
  seed: 0

demos:
  # keyboard: a person at the authors' keyboard, headless (auginsert/demos/operator.py: keys, delayed
  # noisy views, submovements, search, pauses; failed attempts discarded); scripted: the demonstrator
  # that acts on the simulator's truth (docs/demos_augment.md: the two compared); import: an
  # external robomimic-format file (import_path), e.g. keyboard demos from
  # `auginsert teleop`. Demos are in the canonical env.
  source: keyboard
  labels: key      # key: the commands sent; eef_delta: the authors' measured motion / 3 mm
  import_path: null
  seed: 20242025   # the authors' demo-collection seed

augment:
  seed: 12345678       # the authors' cloning seed
  # Replay attempts allowed per demo, as a multiple of the copies it needs (authors: ~1.5).
  max_attempts_factor: 2.0

train:
  model: {type: perceiver_bc}   # the authors' Perceiver-IO + BC-MLP; a scale's `model` overrides fields
  heads:                        # other policy heads on the same encoder (experiments.policy_heads): each
                                # takes train.model's encoder fields (the scale's too), then its own
                                # here and the scale's `heads.<type>` (docs/training.md, "Policy heads")
    perceiver_diffusion:        # Diffusion Policy: 1-D U-Net, DDPM 100 / DDIM 8 steps, horizon 16, runs 8
      max_pad: 7                # the reference's padding (n_action_steps - 1); within noise of 15
      obs_horizon: 2            # the reference's n_obs_steps: selection 0.35 -> 0.47 over 1 (3 seeds x 50)
    perceiver_act:              # ACT: action-query decoder over the latents, CVAE, ensembled
      loss: l2                  # ACT's L1 fits the median of keyboard commands, 0: it stands still
      horizon: 16               # ~26 % of a median keyboard demo (ACT's: 20-25 %); 40: more F/T-limit
      action_steps: 16          # endings, half the speed (docs/measurements/heads_keyboard/README.md)
      mask_pad: true            # ACT's is_pad in the loss and the CVAE encoder (within noise of off)
  rollout_seed: 20252025        # the same selection episodes every round (authors' seed)
  rollout_envs: 16              # envs stepped in lockstep (the policy's rollout batch)
  rollout_workers: 0            # processes holding them (0: in the training process)
  precision: auto               # bf16 autocast where the device runs it natively (CUDA GPUs from
                                # Ampere on; CPUs with AMX / AVX512-bf16), else fp32
  device: auto                  # auto: the GPU when torch sees one, else the CPU; cpu; cuda (an
                                # error where there is none). Rollout envs always run on the CPU
  threads: 1                    # torch threads = the job's cores; two 1-thread trainings side by
                                # side train 1.37x more samples/s on 2 cores than one with 2 threads
  normalize: true               # F/T and proprio by per-channel mean/std of the training split
                                # (saved in the checkpoint; docs/training.md: what it changed)
  ft_std: quantity              # quantity: one std for all forces, one for all torques (the authors
                                # scale forces / 100 and torques / 2 alike); channel: a std per F/T
                                # channel (laptop_amx_2026-12.md: measured against sensor noise)
  # input_scaling: authors      # the authors' F/T / 100 and / 2 clipped to +-1 and raw proprio, with
                                # normalize: false (default ours; docs/training.md "Input scaling")
  stop_when_perfect: true       # end a run after its first selection round with every rollout a
                                # success: no later round can replace that checkpoint (only a
                                # strictly better one does), so the selected weights are the same

evaluate:
  seed: 20262027     # the authors' evaluation seed: every model meets the same episodes
  envs: 10           # envs stepped in lockstep (the policy's batch)
  workers: 0         # env processes per job (0: in the job's process; jobs run side by side instead)
  threads: 1         # torch threads per job
  precision: auto
  device: auto       # where the policy's forward runs (auto, cpu, cuda); the envs stay on the CPU
  videos: 0          # episodes per (model, condition) recorded as GIFs and shown in the report
  job: model         # one job per model, every condition in it (its startup, ~25 s of imports, the
                     # policy and the envs, paid once: docs/measurements/laptop_avx2/README.md), or one
                     # per (model, condition): more jobs to spread over a cluster, same tables

# The experiments behind the figures (paper Figs. 3-6). Each is the cross product of its training
# sets x augmentations per demo (k) x modality settings x the scale's seeds, evaluated under its
# conditions (default: canonical, every factor alone, all_variations). A training run shared by
# several experiments is trained once; k = 0 always means the canonical-data run (training set
# `none`), and a training set without variations ignores k. `plot` says how its figure is drawn
# (auginsert.figures); `caption` goes into the report. A scale may override fields
# (scales.<scale>.experiments.<name>).
experiments:
  canonical:
    title: Success rate without augmentation (Fig. 3)
    caption: >-
      Success rate per evaluation condition of the full model trained on canonical demonstrations
      only; error bars are +-1 std over seeds. The paper finds Grasp Pose the hardest variation.
    train_sets: [none]
    k: [0]
    modalities: [full]
    plot: {x: condition, y: success}
  train_sets:
    title: Training variation sets (Fig. 4)
    caption: >-
      Percent success-rate change from canonical per evaluation condition for models trained with
      different training variation sets (k augmentations per demo); +-1 std over seeds. The paper
      finds base augmentation (grasp + shape + body) shrinks the drops the most, while visual and
      noise augmentation alone do not.
    train_sets: [none, visual, noise, visual_noise, base, base_visual_noise]
    k: [6]
    modalities: [full]
    plot: {x: condition, y: pct_change, hue: train_set}
  augmentations:
    title: Augmentations per demonstration (Fig. 5)
    caption: >-
      Success rate per evaluation condition versus augmented replays per demonstration (base
      training set; k = 0 is the canonical-data model); +-1 std over seeds. The paper finds
      success under Grasp Pose rising with k.
    train_sets: [base]
    k: [0, 2, 4, 6, 8, 10, 12]
    modalities: [full]
    plot: {x: k, y: success, hue: condition, kind: line}
  modality_ablation:
    title: Modality ablation (Fig. 6)
    caption: >-
      Percent success-rate change from canonical per evaluation condition for each modality
      setting, without augmentation (left) and with base augmentation (right); +-1 std over seeds.
      The paper finds No Touch the worst and No Vision close to the full model.
    train_sets: [none, base]
    k: [6]
    modalities: [full, no_vision, no_touch, no_prop, vision_only]
    plot: {x: condition, y: pct_change, hue: modalities, col: train_set}

  policy_heads:
    title: Policy heads on the paper's encoder (beyond the paper)
    caption: >-
      Success rate (top) and the fraction of episodes ended by the force/torque limit (bottom) per
      evaluation condition for BC-MLP (the paper's head), a diffusion head and an ACT chunking head
      on the same Perceiver-IO encoder, trained on canonical data (left) and with base augmentation
      (right); +-1 std over seeds. The paper names Diffusion Policy and ACT as its next step.
    train_sets: [none, base]
    k: [6]
    modalities: [full]
    heads: [perceiver_bc, perceiver_diffusion, perceiver_act]
    plot: {x: condition, y: success, hue: head, col: train_set, more_y: [limit_failure]}

# Policies this workflow did not train, evaluated by its evaluation jobs on every condition with
# the episodes its models meet, beside some of its models (docs/benchmark.md: the protocol; the
# same as `python -m auginsert.benchmark`): `snakemake --cores 2 benchmark` makes
# results/aggregate/benchmark/{success,summary,gaps}.csv and results/figures/benchmark.png.
benchmark:
  in_all: true          # part of the all target (the reference below costs seconds: it renders nothing)
  policies:             # name -> factory package.module:factory, its kwargs, the modality setting of
                        # the observation keys it gets, privileged (it also sees the simulator's state)
    scripted_reference:
      factory: auginsert.benchmark.examples:privileged_scripted
      kwargs: {}
      modalities: no_vision
      privileged: true  # an upper reference, marked "(privileged)" in every table and figure
    robomimic_bc:       # robomimic 0.3.0's BC, trained by robomimic's own code on the base set (every
                        # copy) at the scale's train_steps x batch_size, on proprio + F/T
                        # (auginsert/benchmark/robomimic.py); loaded through its RolloutPolicy
      factory: auginsert.benchmark.robomimic:rollout_policy
      modalities: no_vision
      train: {trainer: "auginsert.benchmark.robomimic:train", train_set: base, kwargs: {}}
  beside: {experiment: modality_ablation, modalities: [full, no_vision]}  # this workflow's models
                        # beside them: the members of an experiment with these modalities (every seed)

variations:
  # The factors of paper Table I. Each lists its *training* instances (used to build augmented
  # datasets and to select checkpoints) and its *evaluation* instances (held out). An instance set
  # is a list of variation entries {type: <registered kind>, [name: <key>], <params>}: see
  # config/README.md for every kind's parameters and a worked example of a new factor.
  # disjoint: true makes loading fail unless no training instance can be an evaluation instance.
  factors:
    grasp_pose:   # per object, peg and hole independently; the gripper moves, the object does not
      disjoint: true   # evaluation adds the y-rotation, which training never has
      train:
        - {type: grasp_pose, x_m: [-0.017, 0.017], z_m: [0.0, 0.014], y_rot_deg: [0.0, 0.0],
           z_rot_deg: [0, 90, 180, 270], thin_peg_x_scale: 0.6}
      eval:
        - {type: grasp_pose, x_m: [-0.017, 0.017], z_m: [0.0, 0.014], y_rot_deg: [-10.0, 10.0],
           z_rot_deg: [0, 90, 180, 270], thin_peg_x_scale: 0.6}
    peg_hole_shape:
      disjoint: true
      train:
        - {type: peg_hole_shape, choices: [key, circle, cross]}
      eval:
        - {type: peg_hole_shape, choices: [arrow, u, pentagon, line, hexagon, diamond]}
    body_shape:
      disjoint: true   # evaluation pegs are all thin
      train:
        - {type: body_shape, peg: [cube, cylinder], hole: [cube, cylinder]}
      eval:
        - {type: body_shape, peg: [cube-thin, cylinder-thin, octagonal-thin], hole: [cube, cylinder, octagonal]}
    scene_appearance:
      disjoint: true   # no floor texture is shared; evaluation adds lighting
      train:
        - {type: floor_texture, choices: [blue-wood, brass-ambra, ceramic, clay, dark-wood, light-wood]}
        - {type: object_colour, rgb: [0.0, 1.0]}
      eval:
        - {type: floor_texture, choices: [cream-plaster, gray-felt, gray-plaster, gray-woodgrain,
            light-gray-floor-tile, light-gray-plaster, metal, pink-plaster, red-wood, steel-brushed,
            steel-scratched, wood-tiles, wood-varnished-panels, yellow-plaster]}
        - {type: object_colour, rgb: [0.0, 1.0]}
        - {type: lighting, direction_deg: [0.0, 28.6], ambient: [-0.1, 0.1], diffuse: [-0.1, 0.1],
           specular: [-0.1, 0.1], off_probability: 0.5, off_ambient: 0.1, off_diffuse: 0.4}
    camera_pose:   # the same range for training and evaluation (paper Table I)
      disjoint: false
      train:
        - {type: camera_pose, translation_m: [-0.04, 0.04], rotation_deg: [0.0, 5.0]}
      eval:
        - {type: camera_pose, translation_m: [-0.04, 0.04], rotation_deg: [0.0, 5.0]}
    sensor_noise:
      disjoint: false
      train:
        - {type: sensor_noise, force_std_n: 5.0, torque_std_nm: 0.15, position_std_m: 0.001, rotation_std_rad: 0.01}
      eval:
        - {type: sensor_noise, force_std_n: 5.0, torque_std_nm: 0.15, position_std_m: 0.001, rotation_std_rad: 0.01}

  # Training variation sets: unions of the listed factors' training instances (paper Fig. 4).
  # Evaluation conditions are derived: canonical, each factor's evaluation instances alone, and
  # all_variations (every factor's evaluation instances composed).
  train_sets:
    none: []
    base: [grasp_pose, peg_hole_shape, body_shape]
    visual: [scene_appearance, camera_pose]
    noise: [sensor_noise]
    visual_noise: [scene_appearance, camera_pose, sensor_noise]
    base_visual_noise: [grasp_pose, peg_hole_shape, body_shape, scene_appearance, camera_pose, sensor_noise]

# Opt-in exports (not part of all): `snakemake --cores 2 lerobot` writes each listed training set's
# dataset as a LeRobotDataset v3.0 under results/export/lerobot/<set>/, with LeRobot's own writer in
# its own environment (make setup-lerobot; docs/lerobot.md).
export:
  lerobot:
    python: .venv-lerobot/bin/python   # the LeRobot environment's interpreter (Python >= 3.12)
    train_sets: [base]
