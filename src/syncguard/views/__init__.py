"""Rendering: the pictures, pages, files and text reports syncguard makes of scenarios, traces
and runs.

Every function here returns data (text reports as rich tables and plain lines) or writes a file
and raises an exception of ours on failure; none prints on its own, asks for input or exits:
:mod:`syncguard.cli` maps the results and exceptions to output and exit codes. The modules
(importing this package imports none of them, nor graphviz or matplotlib):

- :mod:`syncguard.views.files`: the one atomic writer (:func:`~syncguard.views.files.write_atomic`,
  mode ``0666 & ~umask``); a file that cannot be written is an
  :class:`~syncguard.views.files.OutputError`.
- :mod:`syncguard.views.dot`: DOT quoting, and laying a DOT source out with graphviz into an
  ``.svg``, ``.png`` or ``.dot`` file (:class:`~syncguard.views.dot.RenderError`,
  :class:`~syncguard.views.dot.GraphvizNotFound`).
- :mod:`syncguard.views.scenario_map`: the map of a scenario (``syncguard render``).
- :mod:`syncguard.views.plan_versions`: the plan versions of a trace or run record over time
  (``syncguard trace render TRACE -o plans.svg``).
- :mod:`syncguard.views.viewer` (with ``viewer_assets/``): the self-contained HTML trace viewer
  (``syncguard trace render TRACE -o view.html``).
- :mod:`syncguard.views.plots`: matplotlib figures, the paper's Fig. 3 (``syncguard sweep
  --png``) and Fig. 4 (``case_studies/uav_ugv_road/figures.py``).
- :mod:`syncguard.views.verify_text`, :mod:`syncguard.views.plan_report`,
  :mod:`syncguard.views.run_report`, :mod:`syncguard.views.sweep_report`,
  :mod:`syncguard.views.trace_table`: the text (and JSON) reports of ``verify``, ``plan``,
  ``simulate``, ``sweep`` and ``trace show``.
- :mod:`syncguard.views.progress`: the transient progress bar of ``verify`` on a terminal.
"""
