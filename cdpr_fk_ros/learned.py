"""The learned cold start: from the learned map's prediction to the robot's equilibrium.

A trained UFKNN network (:mod:`cdpr_fk_ros.train`) predicts [pose; tensions] for a
measurement. The prediction's pose is usually close (millimetres, tens of milliradians),
but its tensions may be off by many newtons, and Newton steps on the coupled unknowns from
there can wander. So the cold start uses the prediction's pose only:

1. **the statics' tensions** at the predicted pose (non-negative least squares, at least
   5 % of m_E g / m), then the estimator's own corrector from there, with its step bound
   (5 cm, 0.1 rad per update: a trust region), for at most :data:`LEARNED_ITERATIONS`
   updates: the cheap way, enough when the pose is close;
2. else the **energy descent** from the predicted pose
   (:func:`cdpr_fk_ros.equilibrium.relax`): the potential energy of the measured lengths
   needs no tensions, and a descent ends at a stable equilibrium (a local minimum) near
   the predicted one; the corrector from there, with the tensions of that equilibrium and
   its active set (counted: ``UFKNNEstimator.learned_descents``);
3. the seed search only when both fail (counted: ``UFKNNEstimator.learned_fallbacks``).

**Several equilibria.** The trainer solves every training measurement with the seed search
and records where it met more than one stable, plausible equilibrium
(:class:`LearnedSites`). Near such a measurement (one of its :data:`NEIGHBOURS` nearest
training measurements, in the network's normalized inputs, had several), a learned cold
start also runs the seed search and reports the lowest in energy, as a cold start without
the map does; elsewhere the map's answer stands.
"""

from typing import Any

import numpy as np
import numpy.typing as npt

from .typing_ import ArrayLike, FloatArray

#: Corrector updates allowed from the predicted pose and the statics' tensions (step 1).
LEARNED_ITERATIONS = 12
#: A learned cold start also tries the seeds when one of this many nearest training
#: measurements had more than one stable equilibrium.
NEIGHBOURS = 3


class LearnedSites:
    """The training measurements, and which had more than one stable equilibrium.

    Parameters
    ----------
    inputs : array_like, shape (N, m + 6)
        Measurements [lengths; wrench], m, N and N m.
    multiple : array_like of bool, shape (N,)
        True where the trainer's seed search found more than one stable, plausible
        equilibrium.
    x_ref, x_scale : ndarray, shape (m + 6,)
        The network's input normalization: distances are taken in its units.
    """

    def __init__(self, inputs: ArrayLike, multiple: ArrayLike, x_ref: ArrayLike,
                 x_scale: ArrayLike) -> None:
        self.inputs = np.array(inputs, dtype=float)
        self.multiple = np.array(multiple, dtype=bool)
        if self.inputs.ndim != 2 or self.multiple.shape != (len(self.inputs),):
            raise ValueError(f'learned sites: inputs of shape {self.inputs.shape} and '
                             f'multiple of shape {self.multiple.shape} do not match')
        self._scale = np.array(x_scale, dtype=float)
        self._normalized = (self.inputs - x_ref) / self._scale
        self._ref = np.array(x_ref, dtype=float)
        # Only the multiple ones and their neighbourhood matter: nothing to look up
        # when there are none (the usual case).
        self.any = bool(self.multiple.any())

    def near_multiple(self, x: FloatArray) -> bool:
        """True when one of the NEIGHBOURS nearest training inputs to x had several
        stable equilibria."""
        if not self.any:
            return False
        d = self._normalized - (x - self._ref) / self._scale
        distances = np.einsum('ij,ij->i', d, d)
        k = min(NEIGHBOURS, len(distances))
        nearest = np.argpartition(distances, k - 1)[:k]
        return bool(self.multiple[nearest].any())

    def arrays(self) -> dict[str, npt.NDArray[Any]]:
        """For the weights file: ``sites`` and ``sites_multiple``."""
        return {'sites': self.inputs, 'sites_multiple': self.multiple}

    @property
    def share_multiple(self) -> float:
        """The share of training measurements with several stable equilibria."""
        return float(self.multiple.mean()) if len(self.multiple) else 0.0
