"""Operating map of the paper's string at the six S7 points: cost and answers.

Runs ``operating_map`` (quiet and backward starts, forked from one spin-up
per point, each start stopped once settled) at the six operating points of
study S7 on the Table 2 string, and prints the map with its wall time and
simulated seconds. With ``--independent`` it runs instead each point as the
whirl probe did before maps: both starts from the static state, to the full
duration, no fork and no settled stop — the baseline. BENCHMARKS.md
("Operating maps") holds the figures and the command lines.

    python benchmarks/operating_map.py --out s7-map
    python benchmarks/operating_map.py --independent --out s7-independent
    python benchmarks/operating_map.py --fidelity screen --out s7-screen
"""

from __future__ import annotations

import argparse
import time

import drillstring as ds
from drillstring.studies.maps import format_map, operating_map

S7_POINTS = [(40, 50), (40, 150), (60, 110), (100, 50), (100, 70), (100, 150)]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", required=True, help="folder for the cells' result files and map.nc")
    parser.add_argument("--independent", action="store_true",
                        help="the baseline: every start from the static state, to the full duration")
    parser.add_argument("--workers", type=int, default=2, help="starts at once (default 2)")
    parser.add_argument("--duration", type=float, default=60.0, help="longest start, s (default 60)")
    parser.add_argument("--points", default=None, help="RPM:WOB,... instead of the six S7 points")
    parser.add_argument("--fidelity", choices=("full", "screen"), default="full", help="the map's fidelity")
    args = parser.parse_args()
    points = S7_POINTS if args.points is None else [tuple(float(v) for v in p.split(":"))
                                                    for p in args.points.split(",")]
    started = time.perf_counter()
    m = operating_map(ds.presets.paper_bha(), points=points, starts=("quiet", "backward"), duration=args.duration,
                      forked=not args.independent, until_settled=not args.independent, fidelity=args.fidelity,
                      workers=args.workers,
                      threads=1, out=args.out, progress=False)
    print(format_map(m))
    print(f"wall {time.perf_counter() - started:.0f} s, simulated {m.attrs['simulated_time']:.1f} s")


if __name__ == "__main__":
    main()
