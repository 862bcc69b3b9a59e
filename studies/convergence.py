"""The limit of an output as a discretisation setting h goes to 0, from runs at several h.

fit_limit(h, x): x (one value per run, several seeds per h) fitted as x = x0 + c h^p.
  1. The straight line x = a + b h (least squares over every run): if its slope is within two
     standard errors of 0, the output shows no trend over the settings (converged to the
     scatter): x0 is the mean of every run, order NaN.
  2. Otherwise p is the order that fits best (least squares over p in 0.5 ... 4, in steps of
     0.05) and x0, c the straight line in h^p; x0's standard error is that of the intercept of
     this line at the fitted p (the uncertainty of p itself is not propagated). If the best p
     is the smallest, 0.5, the runs do not converge over the settings at any order a
     consistent scheme shows: converging False, and limit and limit_se NaN (an intercept
     extrapolated that far means nothing).
  3. With a trend but only two distinct settings every order fits them alike: the order is not
     determined, so neither is the limit (order and limit NaN, converging False); a limit from
     two settings needs an order assumed, and says so where it is quoted.
Returns {limit, limit_se, order, trend (bool), converging (bool), slope, slope_se} (slope,
slope_se: of step 1).
"""
import math

import numpy as np

ORDERS = np.round(np.arange(0.5, 4.0001, 0.05), 2)


def _line(u, x):
    """Least-squares x = a + b u: (a, b, se_a, se_b, sse)."""
    n = len(u)
    um, xm = u.mean(), x.mean()
    suu = float(((u - um) ** 2).sum())
    b = float(((u - um) * (x - xm)).sum()) / suu
    a = xm - b * um
    sse = float(((x - a - b * u) ** 2).sum())
    s2 = sse / (n - 2) if n > 2 else math.nan
    se_b = math.sqrt(s2 / suu)
    se_a = math.sqrt(s2 * (1.0 / n + um**2 / suu))
    return a, b, se_a, se_b, sse


def fit_limit(h, x):
    h = np.asarray(h, dtype=float)
    x = np.asarray(x, dtype=float)
    keep = np.isfinite(h) & np.isfinite(x)
    h, x = h[keep], x[keep]
    out = {"limit": math.nan, "limit_se": math.nan, "order": math.nan, "trend": False,
           "converging": False, "slope": math.nan, "slope_se": math.nan}
    if len(np.unique(h)) < 2 or len(x) < 3:
        return out
    _a, b, _sa, sb, _ = _line(h, x)
    out["slope"], out["slope_se"] = b, sb
    if not (abs(b) > 2 * sb):
        out["converging"] = True
        out["limit"] = float(x.mean())
        out["limit_se"] = float(x.std(ddof=1) / math.sqrt(len(x)))
        return out
    if len(np.unique(h)) < 3:  # two settings: any order passes through both means
        out["trend"] = True
        return out
    best = None
    for p in ORDERS:
        a, c, sa, _sc, sse = _line(h**p, x)
        if best is None or sse < best[0]:
            best = (sse, p, a, sa)
    _sse, p, a, sa = best
    out.update(order=float(p), trend=True)
    if p > ORDERS[0]:
        out.update(limit=float(a), limit_se=float(sa), converging=True)
    return out
