"""Errors a user can act on, each naming the component, element, key or file at fault."""


class FtcasError(Exception):
    """Base of every error ftcas raises for a user mistake or a failed run (the CLI prints it, no traceback)."""


class ModelError(FtcasError, ValueError):
    """A component or system definition is inconsistent (unknown port, bad parameter...)."""


class SimulationError(FtcasError, RuntimeError):
    """The compiled step returned a failure status (Newton failure, singular Jacobian, bad input)."""

    def __init__(self, message: str, status: int = -1, time: float | None = None):
        super().__init__(message)
        self.status = status
        self.time = time
