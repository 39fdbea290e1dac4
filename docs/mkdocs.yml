site_name: morphomesh
site_description: Finite-element meshes of segmented 2D images by morphological constrained Delaunay triangulation
docs_dir: pages
site_dir: ../site
strict: true
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
nav:
  - Home: index.md
  - Getting started: getting-started.md
  - The method: method.md
  - Labelled images: labels.md
  - Volumes: volumes.md
  - Parameters: parameters.md
  - Formats and solvers: formats.md
  - Representative volume elements: homogenization.md
  - Benchmarks: benchmarks.md
  - API reference: api.md
markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.snippets:
      base_path: !relative $config_dir/..
      check_paths: true
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [../src]
          options:
            docstring_style: numpy
            show_source: false
            members_order: source
            show_root_heading: true
            heading_level: 3
validation:
  nav:
    omitted_files: warn
    not_found: warn
  links:
    not_found: warn
    anchors: warn
