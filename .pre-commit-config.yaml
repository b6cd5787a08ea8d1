# The same checks as CI's `make check` (pip install pre-commit; pre-commit install).
repos:
  - repo: local
    hooks:
      - id: ruff
        name: ruff check
        entry: ruff check
        language: system
        types: [python]
      - id: ruff-format
        name: ruff format
        entry: ruff format --check
        language: system
        types: [python]
      - id: mypy
        name: mypy
        entry: mypy
        language: system
        pass_filenames: false
        types: [python]
      - id: import-linter
        name: import-linter (layers, no circles)
        entry: lint-imports
        language: system
        pass_filenames: false
        types: [python]
