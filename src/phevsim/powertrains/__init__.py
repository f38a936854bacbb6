"""The powertrains the loop composes (:mod:`phevsim.core.kernel`): one module of subsystem steps per topology.

* :mod:`.through_the_road`: the parallel through-the-road hybrid (engine on the front axle, motor on the rear);
  also the conventional car (no motor) and the electric-only modes.
* :mod:`.series`: the series hybrid's genset step, with the through-the-road steps for the rest of the car.
"""
