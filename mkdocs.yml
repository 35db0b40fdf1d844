# Documentation site: MkDocs + mkdocstrings[python] (why: docs/index.md).
# Build: mkdocs build --strict   (warnings are errors; tests/test_docs.py does this)
site_name: pcmkit
site_description: Statics and kinematics of parallel continuum manipulators
docs_dir: docs
site_dir: site
strict: true
theme:
  name: readthedocs
  navigation_depth: 3
exclude_docs: |
  hooks.py
hooks:
  - docs/hooks.py
markdown_extensions:
  - toc:
      permalink: true
  - tables
  - admonition
  - pymdownx.superfences
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
plugins:
  - search
  - autorefs
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [src]
          options:
            docstring_style: numpy
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            show_signature_annotations: true
            separate_signature: true
            members_order: source
            filters: ["!^_"]
            show_if_no_docstring: false
            heading_level: 2
            merge_init_into_class: true
            docstring_options:
              ignore_init_summary: true
nav:
  - Home: index.md
  - Installation: install.md
  - Tutorial: tutorial.md
  - The model:
      - Equations and conventions: model.md
      - The solver (unknowns, residuals, numerics): solver.md
  - Design files: design-files.md
  - Command line: cli.md
  - Workspace maps: workspace.md
  - Trajectories and IMU comparison: trajectories.md
  - Reproducing the paper: reproduce.md
  - Web GUI: gui.md
  - Hardware driver: hardware.md
  - Architecture (developers): architecture.md
  - Project status (developers): status.md
  - API reference:
      - pcmkit: api/pcmkit.md
      - pcmkit.design: api/design.md
      - pcmkit.engine: api/engine.md
      - pcmkit.rod: api/rod.md
      - pcmkit.analysis: api/analysis.md
      - pcmkit.io: api/io.md
      - pcmkit.plot: api/plot.md
      - pcmkit.drivers and pcmkit.hardware: api/drivers.md
      - pcmkit.gui: api/gui.md
      - pcmkit.reproduce: api/reproduce.md
