"""Mean lateral deviation of the drill pipe in result files, over time.

The mean of |R| (lateral displacement over clearance, the 20 Hz snapshots)
over the nodes above the BHA (the deepest section at least 10 m long and
everything below it are left out), printed every two seconds, with the ratio
to the first file: how the pipe's response to the mass-eccentricity load
builds up, and how it depends on the numerics (BENCHMARKS.md, "The pipe's
forced response").

Usage: python benchmarks/pipe_response.py REFERENCE.nc OTHER.nc ... [--every 2]
"""

from __future__ import annotations

import argparse
import os

os.environ.setdefault("HDF5_USE_FILE_LOCKING", "FALSE")

import numpy as np  # noqa: E402
import xarray as xr  # noqa: E402

import drillstring as ds  # noqa: E402
from drillstring import whirl  # noqa: E402


def pipe_deviation(path: str) -> tuple[np.ndarray, np.ndarray]:
    """Snapshot times (s) and mean |R| over the pipe nodes."""
    r = xr.open_dataset(path)
    case = ds.loads_case(r.attrs["case_toml"], source=path)
    top_of_bha = case.length - whirl.default_kick_span(case)[1]
    pipe = r.s.values < top_of_bha
    return r.time.values, np.abs(r.R.values[:, pipe]).mean(axis=1)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("files", nargs="+")
    parser.add_argument("--every", type=float, default=2.0, help="print interval, s")
    args = parser.parse_args()
    series = [pipe_deviation(p) for p in args.files]
    t_ref, r_ref = series[0]
    for t in np.arange(np.ceil(t_ref[0]), t_ref[-1] + 1e-9, args.every):
        i = int(np.argmin(np.abs(t_ref - t)))
        cells = [f"{t:6.1f} s"]
        for tt, rr in series:
            j = int(np.argmin(np.abs(tt - t)))
            if abs(tt[j] - t) > 0.06:
                cells.append(f"{'–':>16}")
                continue
            ratio = rr[j] / r_ref[i] if r_ref[i] > 0 else np.nan
            cells.append(f"{rr[j]:.4f} ({ratio:5.3f})")
        print("  ".join(cells))
    print("columns:", ", ".join(args.files), "— mean |R| over the pipe (ratio to the first)")


if __name__ == "__main__":
    main()
