"""Scan of the action layer's beta, h, tau and input_peak for a fixed global inhibition c (Eq. 22), against tests/dnf_criteria.py.

    python benchmarks/scan_dnf.py [--c 0.3]

Every combination of the grid below is checked on the criteria both shipped parameter sets must
meet (tests/dnf_criteria.py REQUIRED: one bump for one input, nearby inputs merge, the stronger of
two opposite inputs wins, no bump at rest) and on the further ones the tuned set was chosen for
(FURTHER). The inputs are synthetic von Mises bumps (kappa = 8), not any world's. The chosen set is
the passing one with the most passing neighbours in the grid (one step in one parameter: the
middle of the passing region), then the most FURTHER criteria met, then the smallest beta, h
closest to 0, smallest tau and smallest input_peak. Prints the pass counts, the chosen set and its
neighbourhood. sigma, g and n are Table A2's (2 neurons, 3, 36).
"""

from __future__ import annotations

import argparse
import itertools
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from dnf_criteria import FURTHER, REQUIRED  # noqa: E402

from nao_bt.model.config import DNFConfig  # noqa: E402

#: The grid, one tuple per parameter.
GRID: dict[str, tuple[float, ...]] = {
    "beta": (0.25, 0.5, 0.75, 1.0, 1.5, 2.0, 3.0, 4.0, 6.0),
    "h": (-0.5, -1.0, -1.5, -2.0, -3.0, -4.0, -6.0),
    "tau": (1.0, 2.0, 3.0, 5.0),
    "input_peak": (2.0, 4.0, 6.0, 8.0, 12.0, 16.0),
}


def scan(c: float) -> tuple[dict[tuple[int, ...], bool], dict[tuple[int, ...], int]]:
    """Pass/fail of REQUIRED and the number of FURTHER criteria met, per grid index tuple."""
    ok: dict[tuple[int, ...], bool] = {}
    further: dict[tuple[int, ...], int] = {}
    names = list(GRID)
    for idx in itertools.product(*(range(len(v)) for v in GRID.values())):
        values = {n: GRID[n][i] for n, i in zip(names, idx)}
        cfg = DNFConfig(c=c, **values)
        ok[idx] = all(check(cfg) for check in REQUIRED.values())
        further[idx] = sum(check(cfg) for check in FURTHER.values()) if ok[idx] else 0
    return ok, further


def neighbours(idx: tuple[int, ...]) -> list[tuple[int, ...]]:
    """Grid index tuples one step away in one parameter."""
    sizes = [len(v) for v in GRID.values()]
    out = []
    for k, i in enumerate(idx):
        for j in (i - 1, i + 1):
            if 0 <= j < sizes[k]:
                out.append(idx[:k] + (j,) + idx[k + 1:])
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--c", type=float, default=0.3, help="global inhibition c of Eq. 22 (Table A2: 0.3)")
    args = ap.parse_args()
    names = list(GRID)
    ok, further = scan(args.c)
    passing = [i for i, v in ok.items() if v]
    print(f"c = {args.c}: {len(passing)} of {len(ok)} settings meet every required criterion")
    if not passing:
        return

    def key(i: tuple[int, ...]) -> tuple:
        vals = [GRID[n][k] for n, k in zip(names, i)]
        return (-sum(ok[j] for j in neighbours(i)), -further[i], vals[0], -vals[1], vals[2], vals[3])

    best = min(passing, key=key)
    nb = neighbours(best)
    chosen = {n: GRID[n][k] for n, k in zip(names, best)}
    print("chosen:", ", ".join(f"{n} = {v:g}" for n, v in chosen.items()),
          f"({sum(ok[j] for j in nb)} of {len(nb)} grid neighbours pass)")
    cfg = DNFConfig(c=args.c, **chosen)
    for name, check in {**REQUIRED, **FURTHER}.items():
        print(f"  {name}: {'yes' if check(cfg) else 'no'}")
    full = [i for i in passing if further[i] == len(FURTHER)]
    print(f"settings meeting the further criteria too: {len(full)}")
    for n in names:
        vals = sorted({GRID[n][i[names.index(n)]] for i in passing})
        print(f"  {n} among passing settings: {', '.join(f'{v:g}' for v in vals)}")


if __name__ == "__main__":
    main()
