# The reference site: `python -m mkdocs build --strict` (pip install -e '.[docs]'); `site/` is
# the output. The home page is README.md, shown by docs/hooks/root_pages.py.
site_name: mera
site_description: Design, analysis and planning of 2-DOF scissor robot arms
docs_dir: docs
exclude_docs: |
  /hooks/
strict: true

theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy

hooks:
  - docs/hooks/root_pages.py

markdown_extensions:
  - admonition
  - attr_list
  - tables
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.highlight
  - pymdownx.inlinehilite

plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [src]
          options:
            extensions:
              - docs/hooks/sphinx_roles.py:SphinxRoles
            docstring_style: numpy
            members_order: source
            filters: ["!^_"]
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            heading_level: 2
            show_signature_annotations: false
            separate_signature: true
            merge_init_into_class: true

validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn

nav:
  - Home: index.md
  - Model: model.md
  - Arm: arm.md
  - Conventions: conventions.md
  - Calibration: calibration.md
  - Dynamics: dynamics.md
  - Limits: limits.md
  - Benchmarks: benchmarks.md
  - Contributing: contributing.md
  - API reference:
      - Overview: api/index.md
      - Design: api/design.md
      - Kinematics and statics: api/physics.md
      - Deformation: api/deformation.md
      - Analysis: api/analysis.md
      - Compute: api/compute.md
      - Arm: api/arm.md
      - Calibration: api/calibration.md
      - Presentation: api/present.md
