site_name: framekin
site_description: Named coordinate-frame trees and robot kinematics, on the homogeneous 4x4 transforms of the seed chapter
docs_dir: docs
site_dir: site
strict: true
theme:
  name: material
  features: [navigation.sections, content.code.copy]
nav:
  - Home: index.md
  - Tutorials:
      - A camera on the flange: tutorials/hand-eye.md
      - A robot from URDF and SRDF: tutorials/urdf-srdf.md
      - Frames in time and bags: tutorials/time-and-bags.md
      - Workspace maps on Dask: tutorials/dask-workspace.md
      - Drive and record framekin sim: tutorials/sim-recording.md
      - A robot cell with collision: cells.md
  - Conventions: conventions.md
  - The seed chapter: seed.md
  - Frames: frames.md
  - Frames in time: time.md
  - Kinematics: kinematics.md
  - Workspace maps: workspace.md
  - Cells and collision: cells.md
  - The simulated controller: sim.md
  - Pictures: pictures.md
  - Drivers: drivers.md
  - Command line: cli.md
  - Architecture: architecture.md
  - Benchmarks: benchmarks.md
  - API:
      - frames: api/frames.md
      - kinematics: api/kinematics.md
      - drivers: api/drivers.md
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: numpy
            show_source: false
            show_root_heading: true
            members_order: source
            filters: ["!^_"]
markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
  - pymdownx.superfences
