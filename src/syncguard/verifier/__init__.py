"""The verifier: the paper's guarantees as bounded properties, the search over disturbances,
verdicts, and counterexample traces confirmed by the reference executor (docs/design.md §5, §7)."""

from syncguard.model.properties import PROPERTIES, PropertyName, PropertySpec
from syncguard.verifier.check import check
from syncguard.verifier.properties import judge
from syncguard.verifier.replay import Replay, replay
from syncguard.verifier.trace import FORMAT, load_trace, trace_schema
from syncguard.verifier.verdict import Status, Verdict

__all__ = [
    "FORMAT",
    "PROPERTIES",
    "PropertyName",
    "PropertySpec",
    "Replay",
    "Status",
    "Verdict",
    "check",
    "judge",
    "load_trace",
    "replay",
    "trace_schema",
]
