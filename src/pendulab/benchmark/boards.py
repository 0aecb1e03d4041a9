"""The leaderboards pendulab computes: one table from a board's name to what it runs.

A board has a *kind*, which says how an entry is run and scored (:mod:`.leaderboard` holds
one runner per kind), and a *protocol*, which that runner takes: the score of a performance
board (``v1``/``v2`` of :mod:`.scores` on the 10 s swing-up of :mod:`.performance`), the
robustness protocol of a robustness board (:data:`.protocol.PROTOCOLS` or a YAML file), the
uptime run of ``v3``. Pointing a board at another protocol is one line of :data:`BOARDS`.
The real-hardware board is not run: it is built from recordings (``real-v2``).
"""

from __future__ import annotations

from dataclasses import dataclass

from ..errors import OptionError

__all__ = ["Board", "BOARDS", "KINDS", "REAL_BOARD", "check_boards", "PERFORMANCE_COLUMNS"]

#: Kinds of board (how an entry is run): the runners of :mod:`.leaderboard`.
KINDS = ("performance", "robustness", "uptime", "recordings")

#: Criteria columns of the performance, uptime and real-hardware boards (keys of
#: :class:`.scores.Criteria`), in the order the community's boards show them.
PERFORMANCE_COLUMNS = ("swingup_time", "energy", "max_torque", "integrated_torque",
                       "torque_cost", "torque_smoothness", "velocity_cost")


@dataclass(frozen=True)
class Board:
    """One leaderboard.

    Parameters
    ----------
    name : str
        The board's name (``sim-v2``, ...).
    kind : str
        How an entry is run: one of :data:`KINDS`.
    protocol : str
        What the kind's runner takes (a score, a robustness protocol, ...).
    title : str
        A one-line description.

    Raises
    ------
    OptionError
        If ``kind`` is unknown.
    """

    name: str
    kind: str
    protocol: str
    title: str

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise OptionError(f"board {self.name}: unknown kind {self.kind!r}; "
                              f"known: {', '.join(KINDS)}")


#: The boards ``pendulab leaderboard --boards`` knows, by name.
BOARDS = {b.name: b for b in (
    Board("sim-v1", "performance", "v1", "simulation v1: 10 s swing-up, score v1"),
    Board("sim-v2", "performance", "v2", "simulation v2: 10 s swing-up, score v2"),
    Board("robustness-v1", "robustness", "v1", "robustness v1: success over the sweeps"),
    Board("robustness-v2", "robustness", "v2",
          "robustness v2: success over the sweeps and perturbations"),
    Board("v3", "uptime", "v3", "simulation v3: uptime over 60 s with 15 resets"),
    # pendulab's stricter variants (docs/benchmark.md: which differs from the community's how)
    Board("sim-v2-strict", "performance", "v2-strict",
          "simulation v2, strict: the full 10 s run, applied torque, 0.5 N m passive motor"),
    Board("robustness-v2-push", "robustness", "v2-push",
          "robustness v2, pushes: perturbations on both joints"),
    Board("v3-pd", "uptime", "v3-pd", "simulation v3, PD resets (40, 4), no gravity compensation"),
)}
#: The real-hardware board built from ``--recordings`` (score v2, real normalisers).
REAL_BOARD = Board("real-v2", "recordings", "v2",
                   "real hardware v2: best and average of the recorded runs")


def check_boards(names: list[str]) -> list[Board]:
    """The boards of ``names`` in order, each once.

    Raises
    ------
    OptionError
        For an unknown name, naming the known ones.
    """
    unknown = [n for n in names if n not in BOARDS]
    if unknown:
        raise OptionError(f"unknown board{'s' if len(unknown) > 1 else ''} "
                          f"{', '.join(repr(n) for n in unknown)}; known: {', '.join(BOARDS)}")
    return [BOARDS[n] for n in dict.fromkeys(names)]
