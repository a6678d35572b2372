"""Errors raised for bad input: each names the file, the field and the offending id."""

from __future__ import annotations


class InputError(ValueError):
    """Bad instance, solution or argument.

    The message is one line: ``FILE: FIELD (id ID): REASON``. The CLI prints it and
    exits with status 2.
    """

    def __init__(
        self, reason: str, *, field: str = "", id: str | None = None, file: str = ""
    ) -> None:
        self.reason = reason
        self.field = field
        self.id = id
        self.file = file
        super().__init__(self._format())

    def _format(self) -> str:
        where = []
        if self.field:
            where.append(f"field '{self.field}'")
        if self.id is not None:
            where.append(f"(id {self.id!r})")
        parts = [p for p in (self.file, " ".join(where)) if p]
        return ": ".join([*parts, self.reason])

    def with_file(self, file: str) -> InputError:
        """The same error, naming ``file``."""
        return InputError(self.reason, field=self.field, id=self.id, file=file)
