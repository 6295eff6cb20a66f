"""Interactive exploration of the notebooks' chapters: plain callbacks, and a thin ipywidgets UI.

A warm NMPC re-plan takes tens of milliseconds and a bubble plan a few: fast enough to follow a
slider. Each explorer here is a plain object whose ``update(...)`` takes the values the widgets
would give and returns a result (the numbers, the checks or our error message for a setting the
toolkit refuses, and a figure drawn by the chapter's own plot functions); ``widgets()`` builds the
ipywidgets controls around it and calls ``update`` on every change. ipywidgets is imported only
there (``pip install 'switchpot[notebooks]'``): the callbacks run, and are tested, without it or
a browser, and the notebooks call them with set values so that they render statically too.

* :mod:`.nmpc` -- :class:`~switchpot.explore.nmpc.PlanExplorer` (notebook 05): drag the goal
  and the pitch bound, the sinc-collocation plan re-solves warm and redraws;
* :mod:`.navigation` -- :class:`~switchpot.explore.navigation.NavigationExplorer` (02): a room
  seed, the bubble size and the controller, then the chain, the path and the certificate;
* :mod:`.pendulum` -- :class:`~switchpot.explore.pendulum.PendulumGainExplorer` (03): ``kSigma``
  against its certified interval, and the position run it gives;
* :mod:`.helicopter` -- :class:`~switchpot.explore.helicopter.HelicopterGainExplorer` (04):
  ``kt`` and ``kv`` against (5.25), (5.42) and (B.38), and the flight in one bubble;
* :mod:`.ui` -- what they share: :class:`~switchpot.explore.ui.GainInterval` and the widgets,
  :class:`~switchpot.explore.ui.ExplorerUI`.

Importing this package loads none of them.
"""
