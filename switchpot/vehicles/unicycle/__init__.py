"""The unicycle's wing: the Sec. 3.6 experiment loop (:mod:`.experiment`: range sensors, the
physical robot, faults, several robots, their certificates), the kinematic unicycle switched on
geometric feasibility (:mod:`.kinematic`, end of Sec. 3.5.1), their figures
(:mod:`.experiment_plots`) and the built-in runs that draw and write files (:mod:`.jobs`).

The unicycle's navigation itself (Alg. 3.5.1 with controllers A and B) is still in the core,
:mod:`switchpot.switching`; this package imports nothing at import time, so importing one of its
modules loads only what that module needs.
"""
