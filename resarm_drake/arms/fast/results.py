"""Named results of the compiled integrators (numba builds and returns these tuples)."""

from __future__ import annotations

from collections import namedtuple

#: ``resarm_drake.arms.fast.simulate_1dof`` and ``FastArm.simulate`` (both arms).
#: ``xf`` end state; ``grad`` (n_state, m) d xf / d duration_i; ``qmin``, ``qmax`` joint
#: extrema along the trajectory (floats for one dof, (2,) arrays for two); ``times``,
#: ``states`` the recorded samples (empty unless recorded); ``segment_ends`` (m, n_state)
#: the state at the end of each segment (the last row is ``xf``).
SimResult = namedtuple("SimResult",
                       ["xf", "grad", "qmin", "qmax", "times", "states", "segment_ends"])

#: ``resarm_drake.arms.fast.simulate_2dof``: the fields of ``SimResult`` plus
#: ``ext_grad`` (4, m), the derivatives of [qmin1, qmin2, qmax1, qmax2] with respect to
#: the durations, ``n_events``, the number of friction events, and ``forced_steps``, the
#: steps taken across an event the integrator could not resolve (a diagnostic; 0).
TwoDofSimResult = namedtuple("TwoDofSimResult",
                             ["xf", "grad", "qmin", "qmax", "ext_grad", "times", "states",
                              "n_events", "segment_ends", "forced_steps"])
