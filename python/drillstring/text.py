"""How numbers are printed for people: one rule per kind of quantity, so
that every command writes the same value the same way (a time as 4.17 s,
never 4.16887 s in one line and 4.2 s in the next; a length as 10000.25 m
in ``presets`` and in ``info`` alike). Nothing here computes physics."""

from __future__ import annotations

from .formulas import G  # the g of GRMS (9.81 m/s²), so a_r and GRMS print alike


def seconds(t: float) -> str:
    """A time or duration, s, to at most two decimals, without trailing zeros
    (3.2533 → ``3.25 s``, 60.0 → ``60 s``)."""
    return f"{round(float(t), 2):g} s" if abs(t) < 1e5 else f"{float(t):.0f} s"


def metres(x: float) -> str:
    """A length along the string or the hole, m, to the centimetre without
    trailing zeros (10000.25 → ``10000.25 m``, 400.0 → ``400 m``)."""
    return f"{float(f'{float(x):.2f}'):.12g} m"


def in_g(a: float) -> str:
    """An acceleration given in m/s², printed in g (GRMS's g) to three decimals."""
    return f"{float(a) / G:.3f} g"
