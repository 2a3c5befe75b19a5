"""The whole-body-control library of the thesis' controllers (chapters 3-6).

One module per concept, each importing only this library and :mod:`wbc_bench.jit`:
``spatial`` (3.1: adjoints, wrench/twist shifts), ``robot_spec`` (what a controller knows
about a robot), ``model`` (3.2: the Pinocchio model in CoM coordinates), ``contacts``
(3.4: contact models and their QP rows), ``compliance`` (ch. 4), ``estimation`` (5.2),
``linalg`` (kernels on the kinematic tree), ``transition`` (the fader, 6.7.3), ``qp`` (the
wrench-distribution cQP 6.108-6.112, one module per backend, the analytic solution) and
``feasibility`` (3.6: the polyhedron of feasible support wrenches, the support polygon,
plots). See ``docs/architecture.md``.
"""
