site_name: resarm_drake
docs_dir: docs
site_dir: site
nav:
  - Home: index.md
  - Install: install.md
  - Command line: cli.md
  - Python API: api.md
  - Layout: layout.md
  - Benchmarks: benchmarks.md
  - The thesis: thesis.md
  - The model: model.md
  - Your own arm: arms.md
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [.]
          options:
            show_source: false
            show_root_heading: true
            show_root_full_path: false
            show_signature_annotations: true
            separate_signature: true
            docstring_style: numpy
