"""Branch watch: is the equilibrium that a warm start follows still the lowest in energy?

A cold start reports the lowest-energy equilibrium it finds; a warm start then follows
that branch by continuity, as the robot itself does. Along a path another stable
equilibrium can come to lie lower (or the followed one can lose its margin and the robot
jump), and continuity alone would never say so. The watch solves, now and then, the
current measurement from a cold start as well (the cold start's own seed search,
:meth:`cdpr_fk_ros.estimator.Estimator._equilibria`, on a Levenberg-Marquardt estimator of
its own, so the warm estimator's state is untouched) and compares energies. The warm pose
is kept whichever way it comes out, so that a controller does not jump; the verdict is
``SolveResult.branch_excess``: how far the followed branch was above the lowest
equilibrium found, J (0: it is the lowest).

Which search: one watch in FULL_EVERY runs the cold start's whole seed search, which finds
new basins; the others are continuation, one solve from each equilibrium the previous watch
or the cold start found (a few milliseconds in all), so a lower branch that the robot could
jump to is followed as closely as the warm one.

When: a watch starts every PERIOD warm solves, or at once when the stability margin
(looked at every MARGIN_EVERY warm solves) has fallen below MARGIN_DROP times its value at
the previous watch or cold start. Cost: the search runs a slice at a time (one relax chunk
or one solve, a few milliseconds), at most one slice per warm solve, and only while the
watch's time is at most SHARE of the warm solves' time: its amortized cost is at most
1 + SHARE times the solves' alone (plus one slice), whatever the robot. On a robot whose
seed search is long the watches are then further apart than PERIOD. ``inline`` runs the
slice at the end of each solve (the bench); a node sets it False and calls
:meth:`BranchWatch.step` when it is idle.
"""

from __future__ import annotations

from collections.abc import Generator, Iterable
import math
import time
from typing import TYPE_CHECKING

from .equilibrium import potential_energy
from .typing_ import BoolArray, FloatArray

if TYPE_CHECKING:
    from .estimator import EquilibriumSearch, SolveResult
    from .lm import LMEstimator
    from .robot import Robot

#: A watch under way: one slice per step, the search's result at its end.
Search = Generator[None, None, 'EquilibriumSearch']

#: Warm solves between the starts of two watches (1 s at 1 kHz).
PERIOD = 1000
#: The stability margin is looked at every MARGIN_EVERY warm solves; a watch starts when it
#: is below MARGIN_DROP times the margin at the previous watch's start (or cold start).
MARGIN_EVERY = 50
MARGIN_DROP = 0.5
#: The watch's time is at most this share of the warm solves' time.
SHARE = 0.05
#: One watch in FULL_EVERY runs the cold start's whole seed search; the others follow the
#: equilibria that the last one found (continuation: one solve from each).
FULL_EVERY = 10
#: Energies that differ by less than this (J, relative to max(1, |U|)) are equal.
ENERGY_TOLERANCE = 1e-9


class BranchWatch:
    """The branch watch of one estimator (see the module docstring).

    Parameters
    ----------
    robot : Robot
    mu : float
        Penalty weight of Eq. (10) for the watch's own solver.
    period, margin_every, margin_drop, share, full_every : optional
        PERIOD, MARGIN_EVERY, MARGIN_DROP, SHARE and FULL_EVERY.

    Attributes
    ----------
    excess : float
        Verdict of the last watch that finished, J (``SolveResult.branch_excess``).
    lower_pose : ndarray, shape (6,), or None
        The lower equilibrium that watch found, when ``excess`` > 0.
    watched_stamp : float or None
        The stamp (s) of the measurement it solved, when the solve had one.
    watches : int
        Watches finished.
    solve_time, watch_time : float
        Time in the warm solves seen and in the watch's slices, s.
    inline : bool
        Run a slice at the end of each solve.
    """

    def __init__(self, robot: Robot, mu: float, period: int = PERIOD,
                 margin_every: int = MARGIN_EVERY, margin_drop: float = MARGIN_DROP,
                 share: float = SHARE, full_every: int = FULL_EVERY) -> None:
        if not (isinstance(period, int) and period >= 1):
            raise ValueError(f'period must be an int >= 1, got {period!r}')
        if not (0.0 < share < math.inf):
            raise ValueError(f'share must be finite and > 0, got {share!r}')
        self.robot, self.mu = robot, mu
        self.period, self.margin_every = period, margin_every
        self.margin_drop, self.share = margin_drop, share
        self.full_every = full_every
        self.inline = True
        self._searcher: LMEstimator | None = None
        self.forget()
        self.watches = 0
        self.solve_time = self.watch_time = 0.0

    def set_robot(self, robot: Robot) -> None:
        """Watch another platform (the estimator's changed mass or centre of mass): the
        searcher and everything found are the previous one's."""
        self.robot, self._searcher = robot, None
        self.forget()

    def forget(self) -> None:
        """Drop the watch under way and the verdict: the branch has changed (a cold start)."""
        self._search: Search | None = None
        self._since = 0
        self._margin = math.nan
        self._branches: list[tuple[FloatArray, BoolArray]] = []
        self._followed = 0
        self.excess = math.nan
        self.lower_pose: FloatArray | None = None
        self.watched_stamp: float | None = None

    def after(self, result: SolveResult, x: FloatArray, stamp: float | None = None,
              branches: Iterable[tuple[FloatArray, BoolArray]] = ()) -> None:
        """After a solve: set ``result.branch_excess``, start a watch when due, and run a
        slice when ``inline``.

        Parameters
        ----------
        result : SolveResult
            A converged solve; ``recovered`` for a cold start.
        x : ndarray, shape (m + 6,)
            Its input [lengths; wrench].
        stamp : float, optional
            Its stamp, s.
        branches : list of (ndarray, ndarray of bool), optional
            A cold start's: the solutions and active sets of the equilibria it found, for
            the watches to follow.
        """
        if result.recovered:
            # A cold start reports the lowest equilibrium it found: a new branch.
            self.forget()
            self.excess = result.branch_excess = 0.0
            self._margin = result.stability_margin
            self._branches = list(branches)
            return
        self.solve_time += result.solve_time
        self._since += 1
        if self._search is None and (self._since >= self.period or (
                self._since % self.margin_every == 0
                and result.stability_margin < self.margin_drop * self._margin)):
            self._start(result, x, stamp)
        result.branch_excess = self.excess
        if self.inline:
            self.step()

    def _start(self, result: SolveResult, x: FloatArray, stamp: float | None) -> None:
        if self._searcher is None:
            from .lm import LMEstimator
            self._searcher = LMEstimator(self.robot, self.mu)
            self._searcher.watch = None
        m = self.robot.m
        self._since = 0
        self._margin = result.stability_margin
        self._pose = result.pose.copy()
        self._energy = potential_energy(self.robot, result.pose, x[:m], x[m:])
        self._stamp = stamp
        target = self._searcher.problem.target(x)
        if self._branches and self._followed < self.full_every - 1:
            self._followed += 1
            self._search = self._follow(self._searcher, target, x)
        else:
            self._followed = 0
            self._search = self._searcher._equilibria(target, x)

    def _follow(self, searcher: LMEstimator, target: FloatArray, x: FloatArray) -> Search:
        """Continuation: solve x from each equilibrium the last search found, on
        ``searcher`` (a generator, one solve per step); returns an EquilibriumSearch of
        those still there."""
        from .estimator import EquilibriumSearch, SAME_EQUILIBRIUM
        m = self.robot.m
        search = EquilibriumSearch()
        for solution, taut in self._branches:
            result = searcher._solve_active(solution, taut, target, x, warm=True)
            search.tried += 1
            search.iterations += result.iterations
            yield
            if result.converged and \
                    searcher._known(search.found, result.pose, SAME_EQUILIBRIUM) is None:
                search.found.append([result, potential_energy(
                    self.robot, result.pose, x[:m], x[m:]), 1])
        search.found.sort(key=lambda entry: entry[1])
        return search

    @property
    def running(self) -> bool:
        """True while a watch is under way."""
        return self._search is not None

    def step(self) -> bool:
        """Run one slice of the watch under way, if the time budget allows.

        Returns
        -------
        bool
            True when this slice finished the watch (``excess`` is then its verdict).
        """
        if self._search is None or self.watch_time > self.share * self.solve_time:
            return False
        start = time.perf_counter()
        try:
            next(self._search)
            done = None
        except StopIteration as stop:
            done = stop.value
        self.watch_time += time.perf_counter() - start
        if done is None:
            return False
        self._search = None
        self.watches += 1
        self._branches = [(entry[0].solution.copy(), entry[0].taut.copy())
                          for entry in done.found]
        self.watched_stamp = self._stamp
        self.excess, self.lower_pose = self._verdict(done)
        return True

    def _verdict(self, search: EquilibriumSearch) -> tuple[float, FloatArray | None]:
        """(excess, lower pose) of a finished search against the watched warm branch."""
        from .estimator import BASIN_TOLERANCE, Estimator
        if not search.found:
            return math.nan, None
        lowest, energy = search.found[0][0], search.found[0][1]
        excess = self._energy - energy
        if excess <= ENERGY_TOLERANCE * max(1.0, abs(energy)) or \
                Estimator._known(search.found[:1], self._pose, BASIN_TOLERANCE) is not None:
            return 0.0, None
        return float(excess), lowest.pose.copy()
