# Hooks run the project's own pinned tools from .venv (make .venv/.installed), so a commit is
# checked by exactly the versions `make test` uses and nothing is downloaded.
# Install once: .venv/bin/pre-commit install
repos:
  - repo: local
    hooks:
      - id: ruff-check
        name: ruff check
        entry: .venv/bin/ruff check --force-exclude
        language: system
        types_or: [python, pyi]
      - id: mypy
        name: mypy (backend, pyproject.toml's [tool.mypy])
        entry: .venv/bin/mypy
        language: system
        pass_filenames: false
        files: ^backend/
      - id: ruff-format
        name: ruff format --check
        entry: .venv/bin/ruff format --check --force-exclude
        language: system
        types_or: [python, pyi]
