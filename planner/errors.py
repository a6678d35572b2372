"""Errors raised for bad input: each names the file, the field and the offending id."""

from __future__ import annotations


class InputError(ValueError):
    """Bad instance, solution or argument.

    The message is one line: ``FILE: FIELD (id ID): REASON``. The CLI prints it and
    exits with status 2.
    """

    def __init__(self, reason: str, *, field: str = "", id: str | None = None, file: str = "") -> None:
        self.reason = reason
        self.field = field
        self.id = id
        self.file = file
        super().__init__(self._format())

    def _format(self) -> str:
        parts = []
        if self.file:
            parts.append(f"{self.file}:")
        if self.field:
            parts.append(f"field '{self.field}'")
        if self.id is not None:
            parts.append(f"(id {self.id!r})")
        head = " ".join(parts)
        return f"{head}: {self.reason}" if head else self.reason

    def with_file(self, file: str) -> InputError:
        """The same error, naming ``file``."""
        return InputError(self.reason, field=self.field, id=self.id, file=file)
