# The documentation site: `mkdocs serve` (live preview) or `mkdocs build --strict` (into site/).
#
# Why MkDocs + Material + mkdocstrings: the reference content is already Markdown in docs/ (it reads
# the same on GitHub), and mkdocstrings[python] renders the code's reST-style docstrings
# (`:param x:`, `:return:`) into the API pages with `docstring_style: sphinx`, so nothing has to be
# converted. The tutorial pages include their scripts with pymdownx.snippets: the code shown is the
# code the tests run. Install: `pip install -e ".[dev]"` (or `.[docs]`).
site_name: spacearm-snn
site_description: SpaceArmGrasp-v1, a microgravity approach-grasp-lift MuJoCo task, and sb3_snn, spiking actor-critic policies for Stable-Baselines3
docs_dir: docs
site_dir: site
# Every warning (a broken link, a missing anchor, a docstring griffe cannot parse, a page left out
# of the nav) fails the build.
strict: true

validation:
  nav:
    omitted_files: warn
    not_found: warn
    absolute_links: warn
  links:
    not_found: warn
    anchors: warn
    absolute_links: warn
    unrecognized_links: warn

# Not pages: the docs tooling (image script, hooks), and the tutorial scripts' byte-code if something left it there.
exclude_docs: |
  scripts/
  __pycache__/

theme:
  name: material
  # No web fonts: the site reads the same offline.
  font: false
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
    - toc.follow
  palette:
    - scheme: default
      toggle:
        icon: material/brightness-7
        name: Dark mode
    - scheme: slate
      toggle:
        icon: material/brightness-4
        name: Light mode

markdown_extensions:
  - admonition
  - attr_list
  - tables
  - toc:
      permalink: true
  - pymdownx.details
  - pymdownx.highlight
  - pymdownx.inlinehilite
  # `--8<-- "docs/tutorials/01_train_first_snn.py"`: paths relative to the repository root; a
  # missing file is an error, not an empty block.
  - pymdownx.snippets:
      base_path: ["."]
      check_paths: true
  # Math: \( ... \) inline, \[ ... \] or $$ ... $$ displayed, typeset in the browser by the KaTeX
  # shipped in docs/assets/katex (extra_javascript below): nothing is fetched when a page is viewed.
  - pymdownx.arithmatex:
      generic: true
  - pymdownx.superfences:
      custom_fences:
        - name: mermaid
          class: mermaid
          format: !!python/name:pymdownx.superfences.fence_code_format

extra_javascript:
  - assets/katex/katex.min.js
  - assets/katex/contrib/auto-render.min.js
  - assets/katex/render-math.js
extra_css:
  - assets/katex/katex.min.css

hooks:
  - docs/scripts/markdown_pipes.py
  - docs/scripts/results_figures.py

plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: ["."]
          options:
            docstring_style: sphinx
            # reST roles (:class:`X`) and directives as Markdown, `#:` and trailing attribute comments
            # as docstrings: see the extension's module docstring
            extensions:
              - docs/scripts/griffe_rest_roles.py
            # one module per page: the module is the page's title, its members are sections
            heading_level: 1
            show_root_heading: true
            show_source: false
            show_signature_annotations: true
            separate_signature: true
            signature_crossrefs: true
            line_length: 88
            members_order: source
            show_if_no_docstring: false
            merge_init_into_class: true
            filters: ["!^_"]

nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Reference:
      - Environment: environment.md
      - Policy: policy.md
      - Energy model: energy.md
      - Curriculum: curriculum.md
      - Neuromorphic export: nir.md
      - PPO on device tensors: torch-ppo.md
      - Bad input: bad-input.md
  - Tutorials:
      - tutorials/index.md
      - 1. Train your first SNN: tutorials/01_train_first_snn.md
      - 2. Unimodal vs multimodal: tutorials/02_unimodal_vs_multimodal.md
      - 3. Spikes and energy in TensorBoard: tutorials/03_spikes_and_energy_in_tensorboard.md
      - 4. A custom stage and reward term: tutorials/04_custom_curriculum_stage_and_reward_term.md
      - 5. CleanRL-style PPO in plain torch: tutorials/05_cleanrl_style_ppo.md
      - 6. Export to NIR: tutorials/06_export_to_nir.md
  - Results: results.md
  - The microgravity study: study.md
  - Tuning every model: tuning.md
  - SNNPolicy on MuJoCo tasks: mujoco-tasks.md
  - Performance: performance.md
  - API:
      - gym_spacearm:
          - gym_spacearm: api/gym_spacearm.md
          - env: api/gym_spacearm.env.md
          - vector: api/gym_spacearm.vector.md
          - engine: api/gym_spacearm.engine.md
          - kernels: api/gym_spacearm.kernels.md
          - launch: api/gym_spacearm.launch.md
          - cuda_launchers: api/gym_spacearm.cuda_launchers.md
          - backend: api/gym_spacearm.backend.md
          - warp_backend: api/gym_spacearm.warp_backend.md
          - layout: api/gym_spacearm.layout.md
          - control: api/gym_spacearm.control.md
          - start: api/gym_spacearm.start.md
          - microgravity: api/gym_spacearm.microgravity.md
          - conditions: api/gym_spacearm.conditions.md
          - cabin_air: api/gym_spacearm.cabin_air.md
          - rewards: api/gym_spacearm.rewards.md
          - curriculum: api/gym_spacearm.curriculum.md
          - tactile: api/gym_spacearm.tactile.md
          - wrappers: api/gym_spacearm.wrappers.md
          - objects: api/gym_spacearm.objects.md
          - scripted: api/gym_spacearm.scripted.md
          - diagnostics: api/gym_spacearm.diagnostics.md
          - ik: api/gym_spacearm.ik.md
          - vecmath: api/gym_spacearm.vecmath.md
          - ops: api/gym_spacearm.ops.md
          - checks: api/gym_spacearm.checks.md
      - sb3_snn:
          - sb3_snn: api/sb3_snn.md
          - policy: api/sb3_snn.policy.md
          - layers: api/sb3_snn.layers.md
          - initialization: api/sb3_snn.initialization.md
          - neurons: api/sb3_snn.neurons.md
          - surrogate: api/sb3_snn.surrogate.md
          - activity: api/sb3_snn.activity.md
          - energy: api/sb3_snn.energy.md
          - energy_report: api/sb3_snn.energy_report.md
          - quantization: api/sb3_snn.quantization.md
          - delta: api/sb3_snn.delta.md
          - regularization: api/sb3_snn.regularization.md
          - normalization: api/sb3_snn.normalization.md
          - nonfinite: api/sb3_snn.nonfinite.md
          - export: api/sb3_snn.export.md
          - checkpoints: api/sb3_snn.checkpoints.md
          - provenance: api/sb3_snn.provenance.md
          - curriculum: api/sb3_snn.curriculum.md
          - outcomes: api/sb3_snn.outcomes.md
          - demonstrations: api/sb3_snn.demonstrations.md
          - callbacks: api/sb3_snn.callbacks.md
          - vec_env: api/sb3_snn.vec_env.md
          - torch_ppo: api/sb3_snn.torch_ppo.md
          - torch_ppo.env: api/sb3_snn.torch_ppo.env.md
          - torch_ppo.normalization: api/sb3_snn.torch_ppo.normalization.md
          - torch_ppo.storage: api/sb3_snn.torch_ppo.storage.md
          - torch_ppo.algorithm: api/sb3_snn.torch_ppo.algorithm.md
          - torch_ppo.runner: api/sb3_snn.torch_ppo.runner.md
      - spacearm_lab:
          - spacearm_lab: api/spacearm_lab.md
          - recipe: api/spacearm_lab.recipe.md
          - run_folder: api/spacearm_lab.run_folder.md
          - progress: api/spacearm_lab.progress.md
          - train: api/spacearm_lab.train.md
          - train_torch: api/spacearm_lab.train_torch.md
          - evaluation: api/spacearm_lab.evaluation.md
          - evaluate: api/spacearm_lab.evaluate.md
          - quantize: api/spacearm_lab.quantize.md
          - energy_report: api/spacearm_lab.energy_report.md
          - energy_front: api/spacearm_lab.energy_front.md
          - study: api/spacearm_lab.study.md
          - ablation: api/spacearm_lab.ablation.md
          - stats: api/spacearm_lab.stats.md
          - sensitivity: api/spacearm_lab.sensitivity.md
          - search_space: api/spacearm_lab.search_space.md
          - tuning: api/spacearm_lab.tuning.md
          - ray_engine: api/spacearm_lab.ray_engine.md
