# The documentation site: scripts/docs.sh builds it (offline) into site/.
site_name: tdcr
site_description: Kinematics and DCM motion planning of tendon-driven continuum robots, with a Rust core
docs_dir: docs
site_dir: site
strict: true
hooks:
  - scripts/mkdocs_hooks.py

theme:
  name: material
  font: false  # no web fonts: the site builds and reads offline
  features:
    - navigation.sections
    - content.code.copy

nav:
  - Home: index.md
  - Notebooks:
      - Quick start: notebooks/01_quickstart.ipynb
      - The paper's figures: notebooks/02_paper_figures.ipynb
      - MuJoCo comparison: notebooks/03_mujoco_comparison.ipynb
      - Conventions and errata: notebooks/04_conventions_and_errata.ipynb
      - Goal-directed planning: notebooks/05_plan_to.ipynb
      - Interactive 3-D: notebooks/06_interactive_3d.ipynb
  - Guides:
      - Install: guides/install.md
      - Planning a motion: guides/planning.md
      - Statics under load: guides/statics.md
      - Comparing with MuJoCo: guides/mujoco.md
      - Plotting: guides/plotting.md
      - Running a plan in MuJoCo: execute.md
      - Inverse kinematics: ik.md
      - Sweeps and Dask: sweeps.md
      - Interactive 3-D: viz.md
  - Design:
      - The planner's structure: planner.md
      - Whole-arm QP planner: planner_qp.md
      - The statics model: statics.md
      - Wheels and releases: install.md
      - Errata: errata.md
      - Reliability: reliability.md
      - Benchmarks: benchmarks.md
  - API:
      - tdcr: api/tdcr.md
      - tdcr.ik: api/ik.md
      - tdcr.statics: api/statics.md
      - tdcr.plot: api/plot.md
      - tdcr.viz: api/viz.md
      - tdcr.mujoco and tdcr.mjcf: api/mujoco.md
      - tdcr.scenarios: api/scenarios.md
      - Command line: api/cli.md

markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.snippets:
      base_path: ["."]
      check_paths: true

plugins:
  - search
  - mkdocs-jupyter:
      execute: false  # docs/notebooks/ holds executed copies (scripts/execute_notebooks.sh)
      include_source: true
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [python]
          options:
            docstring_style: google
            extensions:
              - scripts/griffe_roles.py:SphinxRoles
            show_source: false
            show_root_heading: true
            show_signature_annotations: true
            separate_signature: true
            members_order: source
            filters: ["!^_"]
            merge_init_into_class: true
            inherited_members: true
            docstring_options:
              warn_missing_types: false  # types are in the signatures
