"""The exceptions of flexwing.

Every error of the library reaches Python as one of these classes; ``str(e)`` is the message
the command line prints.
"""


class FlexwingError(Exception):
    """Base class of every flexwing error."""


class DeckError(FlexwingError, ValueError):
    """A deck is wrong: which file, which field (a dotted path such as
    ``members.wing.section.GJ``; empty for a syntax error) and what is wrong."""

    def __init__(self, file, field, message):
        self.file = file
        self.field = field
        self.message = message
        super().__init__(file, field, message)

    def __str__(self):
        if self.field:
            return f"{self.file}: {self.field}: {self.message}"
        return f"{self.file}: {self.message}"

    def __reduce__(self):
        return (DeckError, (self.file, self.field, self.message))


class StudyError(DeckError):
    """A study file is wrong (or its deck): which file, which field (``design.params[0].path``),
    what is wrong; raised before any point runs."""

    def __reduce__(self):
        return (StudyError, (self.file, self.field, self.message))


class AnalysisRefused(FlexwingError, ValueError):
    """The analysis does not apply to this model or request (a free-flying model in a wing
    analysis, more modes than the model has, speeds out of order)."""

    def __init__(self, message, *_):
        self.message = message
        super().__init__(message)

    def __str__(self):
        return self.message


class SolveError(FlexwingError, RuntimeError):
    """A solver failed (Newton did not converge, an eigen search failed): no result is
    returned dressed as a converged one."""

    def __init__(self, message, *_):
        self.message = message
        super().__init__(message)

    def __str__(self):
        return self.message
