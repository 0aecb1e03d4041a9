site_name: pendulab
site_description: The acrobot/pendubot double pendulum platform
docs_dir: docs
site_dir: site
strict: true
theme:
  name: material
  features: [navigation.sections, content.code.copy]
hooks:
  - tools/docs_hooks.py
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [src]
          options:
            extensions:
              - tools/griffe_roles.py:SphinxRoles
            docstring_style: numpy
            show_source: false
            members_order: source
            show_signature_annotations: true
            separate_signature: true
            show_if_no_docstring: true
            filters: ["!^_"]
            merge_init_into_class: true
            show_submodules: true
validation:
  links: {not_found: warn, anchors: warn, unrecognized_links: warn}
markdown_extensions:
  - admonition
  - attr_list
  - tables
  - toc:
      permalink: true
  - pymdownx.highlight
  - pymdownx.superfences
exclude_docs: |
  examples/
nav:
  - Home: index.md
  - User guide:
      - concepts.md
      - architecture.md
      - params.md
      - dynamics.md
      - simulation.md
      - filters.md
      - control.md
      - trajopt.md
      - roa.md
      - sysid.md
      - benchmark.md
      - hardware.md
      - contributing.md
  - Commands: commands/
  - Examples: gallery/
  - API reference: api/
