"""chute from Python: read results (chute.results), draw the paper's figures
(chute.report, `chute report`), and talk to a chuted (chute.Client)."""

from . import results  # noqa: F401
from .results import Results, ResultsError, load  # noqa: F401

__all__ = ["results", "load", "Results", "ResultsError", "Client"]


def __getattr__(name):
    # The client needs grpcio and the generated stubs; reading results does not.
    if name in ("Client", "ChuteError"):
        from . import client
        return getattr(client, name)
    raise AttributeError(f"module 'chute' has no attribute '{name}'")
