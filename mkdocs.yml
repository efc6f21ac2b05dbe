site_name: Steakhouse
site_description: User studies of human-robot collaboration under a limited field of view
docs_dir: docs
site_dir: site
strict: true
theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
  palette:
    primary: brown
hooks:
  - docs/hooks/reference.py
markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
  - pymdownx.superfences
exclude_docs: |
  hooks/
validation:
  links:
    not_found: warn
    anchors: warn
    absolute_links: warn
    unrecognized_links: warn
nav:
  - Home: index.md
  - Tutorials:
      - Your first study: tutorials/first-study.md
      - Configure factors, layouts and questionnaires: tutorials/configure-study.md
      - Pilot and power before recruiting: tutorials/pilot-and-power.md
      - Run on Prolific: tutorials/prolific.md
      - Analyse and export: tutorials/analyse-export.md
      - Several instances behind HAProxy: tutorials/several-instances.md
      - Add a planner, a layout, a DV: tutorials/extend.md
  - Guides:
      - Running the platform: guide/running.md
      - First person and VR: guide/first-person.md
      - Simulation and experiments: guide/simulation.md
      - Sweeps beyond one machine: beyond-one-machine.md
      - How the robot plans: guide/planner.md
      - Simulated humans unlike the robot's model: guide/human-models.md
      - Environments for training agents: environments.md
      - Layouts and Overcooked-AI files: layouts.md
      - The participant's experience: participant-experience.md
      - Reliability and hardening: reliability.md
  - Reference:
      - Command line: reference/cli.md
      - Study config: reference/study-config.md
      - Export codebook: reference/codebook.md
      - HTTP API: reference/http-api.md
      - Websocket: websocket.md
  - Results: results/index.md
  - Architecture: architecture.md
