"""The scenario file format (``format: syncguard/1``, docs/design.md §6).

Load and validate scenario files with located errors, and get the format's JSON Schema.
"""

from syncguard.scenario.document import CheckEntry, EstimateEntry, Location, Scenario
from syncguard.scenario.loader import load_scenario, parse_scenario
from syncguard.scenario.schema import FORMAT, scenario_json_schema

__all__ = [
    "FORMAT",
    "CheckEntry",
    "EstimateEntry",
    "Location",
    "Scenario",
    "load_scenario",
    "parse_scenario",
    "scenario_json_schema",
]
