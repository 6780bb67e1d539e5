"""The verifier: the paper's guarantees as bounded properties, the search over disturbances,
verdicts, and counterexample traces confirmed by the reference executor (docs/design.md §5, §7)."""

from syncguard.verifier.check import Verdict, check
from syncguard.verifier.properties import PROPERTIES, PropertySpec, judge
from syncguard.verifier.trace import FORMAT, Replay, load_trace, replay, trace_schema

__all__ = [
    "FORMAT",
    "PROPERTIES",
    "PropertySpec",
    "Replay",
    "Verdict",
    "check",
    "judge",
    "load_trace",
    "replay",
    "trace_schema",
]
