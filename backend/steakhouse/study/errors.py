"""The one error a study config raises: every problem found, each naming the file and field."""

from __future__ import annotations


class StudyError(ValueError):
    """A study config is invalid. `problems` lists every problem, each prefixed by its file."""

    def __init__(self, problems: list[str]) -> None:
        self.problems = list(problems)
        super().__init__("\n".join(self.problems))
