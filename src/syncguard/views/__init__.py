"""Rendering: the pictures, pages and files syncguard makes of scenarios, traces and runs.

Every function here returns data or writes a file and raises an exception of ours on failure;
none prints, asks for input or exits: :mod:`syncguard.cli` maps the results and exceptions to
output and exit codes. The modules (importing this package imports none of them, nor graphviz
or matplotlib):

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
"""
