"""syncguard: plan and verify multi-agent missions under opportunistic synchronization.

Agents (UAVs, UGVs, any robots) receive new plans only when they happen to be in communication.
syncguard turns a mission into a finite transition system, plans it with z3 under the paper's
sync constraints (Thelasingha et al., arXiv 2503.12457, Algorithms 1 and 3), runs the
plan–execute loop with disturbances and recovery (Algorithm 2), and checks the paper's
guarantees over a bounded horizon and disturbance envelope.

Where to start::

    from syncguard.scenario import load_scenario    # a YAML mission -> Scenario (.mission)
    from syncguard.planner import SyncPlanner       # the sync-constrained planner
    from syncguard.executor import run              # the reference plan–execute loop
    from syncguard.verifier import PropertySpec, check   # a property -> Verdict

    scenario = load_scenario("case_studies/fig2_demo/scenario.yaml")
    result = run(scenario.mission, SyncPlanner(scenario.mission))
    verdict = check(scenario, PropertySpec("sync", agent="A2"))
    print(result.outcome.task_time, verdict.status)

Packages, each building only on those before it: ``syncguard.model`` (the abstraction, no
solver), ``syncguard.scenario`` (the file format), ``syncguard.encodings`` (the only z3 user),
``syncguard.planner``, ``syncguard.executor``, ``syncguard.verifier``, ``syncguard.views``
(pictures and files), ``syncguard.cli`` (the ``syncguard`` command). Every error syncguard
raises is a :class:`SyncguardError`; bad input is a :class:`ScenarioError` (also a
``ValueError``) carrying located problems; the whole hierarchy is in
``syncguard.model.exceptions``. The design, the architecture and the readings taken are in the
repository's ``docs/`` (``design.md``, ``architecture.md``, ``semantics.md``).
"""

from syncguard.model.exceptions import DisturbanceError as DisturbanceError
from syncguard.model.exceptions import InternalError as InternalError
from syncguard.model.exceptions import ModelError as ModelError
from syncguard.model.exceptions import PlanError as PlanError
from syncguard.model.exceptions import ScenarioError as ScenarioError
from syncguard.model.exceptions import SyncguardError as SyncguardError
from syncguard.model.exceptions import TransitionError as TransitionError

__version__ = "0.1.0"

# Only the version is listed, so that ``help(syncguard)`` is the guide above rather than pages of
# inherited exception methods; the exceptions stay importable from here.
__all__ = ["__version__"]
