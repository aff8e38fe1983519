"""stickslip: a design advisor for friction-induced stick-slip vibration.

A block of mass m (kg) dragged by a spring k (N/m) and a damper c (N*s/m) whose far
end moves at u (m/s), over a surface with static friction F_s above kinetic friction
F_c (N). Every quantity is in SI units. The stiction model is solved exactly;
Stribeck and LuGre friction numerically.

Each function answers as the command line does: the dict of a query holds the JSON
keys and values of ``stickslip COMMAND FILE --format json``, and a bad problem raises
``ProblemError`` with the CLI's message. Ctrl-C stops a computation at its next check
(a sweep's chunk, an advisor's round, a batch of designs) with KeyboardInterrupt.
"""

from os import PathLike
from typing import Any, Dict, List, Literal, Mapping, Optional, Sequence, Union

import numpy as np
import numpy.typing as npt

__version__: str

ArrayLike = Union[float, int, bool, npt.ArrayLike]
Json = Any

class ProblemError(ValueError):
    """A problem, an argument or a file's content that is not valid. The message is
    the command line's: it names the field, the value and the allowed range (and the
    file or the override the value came from)."""

class Problem:
    """A problem: the text of a problem file and the overrides applied to it, in
    order. Each call parses it again, as the command line parses a file with its
    ``--set`` flags."""

    @staticmethod
    def from_toml(text: str) -> "Problem":
        """A problem from the text of a problem file (TOML)."""
    def to_toml(self) -> str:
        """The problem as TOML text, every override applied."""
    def with_(self, **fields: Any) -> "Problem":
        """A copy with fields changed, e.g. ``p.with_(**{"system.mass": 2.0})``
        (the command line's ``--set system.mass=2.0``). A change that makes a valid
        design invalid raises ProblemError here, not at the first computation."""
    @property
    def origin(self) -> str:
        """The file the problem was read from, or ``<problem text>``."""

def load(path: Union[str, PathLike], set: Optional[Mapping[str, Any]] = None) -> Problem:
    """Read a problem file; ``set`` overrides fields as ``--set PATH=VALUE`` does.
    A missing or unreadable file raises OSError (FileNotFoundError, ...); an override
    that makes the file's valid design invalid raises ProblemError."""

def simulate(problem: Problem) -> Dict[str, Json]:
    """The metrics of the problem's design (``simulate --format json``)."""

def series(problem: Problem, step: Optional[float] = None) -> Dict[str, np.ndarray]:
    """The time series of ``simulate --series``: float arrays ``t`` (s), ``x`` (m),
    ``v`` (m/s), ``friction`` (N) and the string array ``mode`` (``stick``/``slip``),
    and for a motor drive ``motor_speed`` (m/s) and ``motor_torque`` (N); a sample
    every ``step`` seconds (default ``simulation.output_step``) and at every stick and
    break-away."""

def sweep(problem: Problem, threads: Optional[int] = None) -> Dict[str, np.ndarray]:
    """Every point of the problem's ``[sweep]`` grid: one 1-D array per column of
    ``stickslip sweep``'s CSV, named as its header names them (the swept parameters as
    the file names them, then the metrics, a motor drive's four after them; NaN where a
    metric is undetermined). ``pandas.DataFrame(ss.sweep(p))`` is the CSV at full
    precision (the CSV rounds to 12 significant digits). Ctrl-C stops it."""

def simulate_many(
    *,
    mass: Optional[ArrayLike] = None,
    stiffness: Optional[ArrayLike] = None,
    damping_ratio: Optional[ArrayLike] = None,
    damping: Optional[ArrayLike] = None,
    drive_velocity: Optional[ArrayLike] = None,
    kinetic_force: Optional[ArrayLike] = None,
    mu: Optional[ArrayLike] = None,
    gravity: Optional[ArrayLike] = None,
    static_ratio: Optional[ArrayLike] = None,
    static_force: Optional[ArrayLike] = None,
    drive_inertia: Optional[ArrayLike] = None,
    drive_kp: Optional[ArrayLike] = None,
    drive_ki: Optional[ArrayLike] = None,
    drive_torque_limit: Optional[ArrayLike] = None,
    damper: Literal["drive", "ground"] = "drive",
    threads: Optional[int] = None,
) -> Dict[str, np.ndarray]:
    """The metrics of many stiction designs at once. The arguments are numbers or
    arrays, broadcast together as numpy does; give exactly one of each pair
    (``damping_ratio``/``damping``, ``mu``/``kinetic_force``,
    ``static_ratio``/``static_force``), as in problem files. ``drive_inertia``,
    ``drive_kp`` and ``drive_ki`` (with ``drive_torque_limit`` or not) drive the
    spring by a motor under PI speed control (``[drive] model = "motor"`` with
    ``inertia``, ``kp``, ``ki``, ``torque_limit``); some of them without the others
    raise ProblemError. Returns one array of the broadcast shape per metric: floats
    (NaN where undetermined), ``stick_count`` int64, ``stick_slip`` bool,
    ``steady_sliding`` 1.0/0.0/NaN, and with a motor ``severity``,
    ``motor_speed_amplitude``, ``peak_motor_torque``, ``sliding_mode_damping``. Runs on ``threads``
    worker threads (default all cores) without the GIL; the result is the same for
    any thread count. A bad element raises ProblemError naming its index; Ctrl-C
    stops it between batches; at most 3e7 designs per call."""

def margin(problem: Problem) -> float:
    """The velocity margin v_min/u of the problem's design (> 0: no stick-slip)."""

def min_damping(problem: Problem, margin: Optional[float] = None) -> Dict[str, Json]:
    """The least damping that removes stick-slip over the envelope
    (``min-damping --format json``); ``margin`` in place of ``design.margin``.
    Check ``status``: an answer that failed its re-simulation is ``unverified``."""

def design(problem: Problem, margin: Optional[float] = None) -> Dict[str, Json]:
    """The cheapest change of the ``[[design.vary]]`` parameters that removes
    stick-slip over the envelope (``design --format json``)."""

def safe_region(problem: Problem, x: Optional[str] = None, y: Optional[str] = None) -> Dict[str, Json]:
    """Safe intervals of parameter ``x``, the boundary over ``x`` and ``y``, or the
    design on the universal chart zeta*(beta) (``safe-region --format json``)."""

def compare(problem: Problem, models: Optional[Sequence[Literal["stiction", "stribeck", "lugre"]]] = None) -> Json:
    """The design under several friction models, the first the reference
    (``compare --format json``)."""

def report(problem: Problem, out: Union[str, PathLike] = "report") -> List[str]:
    """Write the guideline report (report.html, report.md, the figures) into the
    directory ``out``; returns the paths written."""

def risk(problem: Problem) -> Dict[str, Json]:
    """The probability of stick-slip (or of missing ``design.margin`` or
    ``design.max_sticking_time``) when parameters follow the file's ``[uncertainty]``
    distributions, with its 95 % interval, how it was found and the Sobol indices
    (``risk --format json``)."""


def identify(
    problem: Problem,
    then: Optional[Literal["min-damping", "design"]] = None,
    out: Optional[Union[str, PathLike]] = None,
    models: Optional[List[Literal["stiction", "stribeck", "lugre"]]] = None,
) -> Dict[str, Json]:
    """Fit the model to the problem's ``[measurement]`` (``identify --format json``);
    ``then`` runs that query on the identified model too; ``out`` receives
    identified.toml (and fit.csv, fit.svg for a time record). ``models`` (or the
    file's ``identify.models``) fits each friction model to a friction record and
    compares them (``identify --models``)."""
