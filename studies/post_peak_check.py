"""Would a post-peak stop of the unconfined compression have kept each run's peak?

Reads the compress time series of run files that went on to final_strain and replays on them the
stop of stage.compress (solver/stages/compress.cpp): the first sampled row where the stress is
below FRACTION of the peak so far, the strain at least STRAIN times the strain of that peak, and
at least BROKEN of the stage's bonds have broken. A run is WRONG when a higher peak comes after
that row: the stop would have read a lower strength. Prints the wrong runs and, per criterion, how
many there are and the mean share of the compression's strain the runs would have needed.

The solver checks every step, the series holds every `output.every`-th: a stop between two rows
comes no later than the row after it, so a run this finds right is right in the solver too unless
its peak falls between the two rows.

    /usr/bin/python3 studies/post_peak_check.py RUN.h5 [RUN.h5 ...] [--fraction 0.7 0.8]
        [--strain 1.0 1.25] [--broken 0 0.01]
"""
import argparse
import itertools
import sys

import h5py
import numpy as np


def series(path):
    """(strain, stress, broken in the stage, bonds at its start, final strain), or None."""
    with h5py.File(path, "r") as f:
        if "timeseries/compress" not in f:
            return None
        g = f["timeseries/compress"]
        if "post_peak_fraction" in g.attrs and float(g.attrs["post_peak_fraction"]) > 0:
            return None  # stopped already: nothing after the stop to compare with
        broken = g["n_broken_tension"][()] + g["n_broken_shear"][()]
        made = float(g["n_bonds"][0] + broken[0])
        return (g["strain"][()], g["stress"][()], broken - broken[0], made,
                float(g.attrs["final_strain"]))


def stop_row(strain, stress, broken, made, fraction, strain_factor, broken_fraction):
    """The first row where the stage's stop would hold, or None."""
    best = 0
    for k in range(len(stress)):
        if stress[k] > stress[best]:
            best = k
        peak = stress[best]
        if (peak > 0 and strain[k] >= strain_factor * strain[best] and stress[k] < fraction * peak
                and broken[k] > 0 and broken[k] >= broken_fraction * made):
            return k
    return None


def main(argv):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("runs", nargs="+")
    p.add_argument("--fraction", type=float, nargs="+", default=[0.5, 0.7, 0.8])
    p.add_argument("--strain", type=float, nargs="+", default=[1.0, 1.25])
    p.add_argument("--broken", type=float, nargs="+", default=[0.0, 0.01])
    a = p.parse_args(argv)
    runs = [(r, s) for r in a.runs if (s := series(r)) is not None]
    print(f"{len(runs)} runs to final_strain")
    for crit in itertools.product(a.fraction, a.strain, a.broken):
        wrong, share = [], []
        for path, (e, s, b, made, final) in runs:
            k = stop_row(e, s, b, made, *crit)
            if k is None:
                share.append(1.0)
                continue
            share.append(e[k] / final)
            if s[: k + 1].max() < s.max():
                wrong.append(f"  {path}: stop at strain {e[k]:.4f} with peak {s[:k + 1].max():.4g} Pa, "
                             f"later {s.max():.4g} Pa at {e[int(np.argmax(s))]:.4f}")
        print(f"fraction {crit[0]}, strain {crit[1]}, broken {crit[2]}: {len(wrong)} wrong, "
              f"mean share of the strain run {np.mean(share):.3f}")
        for w in wrong:
            print(w)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
