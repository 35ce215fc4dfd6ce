#!/usr/bin/env python3
"""Independent references for trilab's paired-comparison statistics (src/experiments/comparison/).

Run from the repository root:
    python3 -m venv .venv-fixtures
    .venv-fixtures/bin/pip install scipy==1.17.1 numpy==2.4.6   # the pins of requirements-fixtures.txt
    .venv-fixtures/bin/python scripts/comparison_fixtures.py
It writes tests/fixtures/comparison/*.json, read by tests/comparison_scipy.rs (no Python
needed there). The output is deterministic: running it again rewrites the same files.

- wilcoxon.json: seeded sets of differences covering every path of scipy.stats.wilcoxon's
  defaults (zero_method "wilcox", correction False, two-sided, method "auto"): exact
  (n <= 50, no ties, no zeros), exhaustive permutation (n <= 13 with ties or zeros) and the
  normal approximation with the tie correction of the variance (n > 50, or 14..50 with
  ties or zeros), and their p-values. Where scipy's path can be forced ("exact",
  "asymptotic") the forced p-value is checked equal to the "auto" one.
- bootstrap.json: scipy.stats.bootstrap(method="percentile") 95 % intervals of the mean
  and the median with 20000 resamples, and for each bound the band of values a
  B-resample estimate must fall in (see `band`).
- holm.json: Holm-Bonferroni adjusted p-values, written here in numpy.
- compare.json: two methods' errors over two levels with failures, their relative
  differences as trilab defines them, the failure counts and the Wilcoxon p-values of
  the shared differences and of the failures-as-losses ones.
"""

import json
import os

import numpy as np
import scipy
from scipy import stats

assert scipy.__version__ == "1.17.1", scipy.__version__

OUT = os.path.join("tests", "fixtures", "comparison")
SCIPY_RESAMPLES = 20000
# Bootstrap resample counts the Rust tests use: trilab's BOOTSTRAP_RESAMPLES and a tenfold.
TEST_RESAMPLES = (2000, 20000)
# Width of the acceptance band, in Monte Carlo standard errors.
BAND_STANDARD_ERRORS = 4.0
TAIL = 0.025


def relative_difference(a, b):
    """r = (b - a) / ((|a| + |b|) / 2), 0 when both are 0 (trilab's definition)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    with np.errstate(invalid="ignore", divide="ignore"):
        r = (b - a) / ((np.abs(a) + np.abs(b)) / 2.0)
    return np.where((a == 0) & (b == 0), 0.0, r)


def auto_path(d):
    """The p-value path scipy 1.17's method="auto" takes for the differences d."""
    n = d.size
    nonzero = d[d != 0]
    has_ties = np.unique(np.abs(nonzero)).size < nonzero.size
    if n > 50:
        return "asymptotic"
    if not has_ties and nonzero.size == n:
        return "exact"
    if n <= 13:
        return "permutation"
    return "asymptotic"


def wilcoxon_case(name, d):
    d = np.asarray(d, float)
    path = auto_path(d)
    p = float(stats.wilcoxon(d).pvalue)
    if path in ("exact", "asymptotic"):
        forced = float(stats.wilcoxon(d, method=path).pvalue)
        assert forced == p, (name, path, forced, p)
    nonzero = d[d != 0]
    return {
        "name": name,
        "path": path,
        "n": int(d.size),
        "zeros": int(d.size - nonzero.size),
        "tie_groups": int(nonzero.size - np.unique(np.abs(nonzero)).size),
        "differences": d.tolist(),
        "p_value": p,
    }


def band(distribution, p, resamples):
    """Values a p-quantile estimate from `resamples` resamples falls in, judged from scipy's
    bootstrap distribution of SCIPY_RESAMPLES resamples.

    The empirical CDF at a p-quantile estimate from B resamples is p to within a standard
    error sqrt(p (1 - p) / B); scipy's distribution stands in for the true one with its own
    sqrt(p (1 - p) / SCIPY_RESAMPLES). The band is the range of scipy's distribution
    between the probabilities p -+ BAND_STANDARD_ERRORS * s, s the two combined, its ends
    taken outward ("lower" and "higher" order statistics) so a discrete distribution keeps
    its atoms.
    """
    s = np.sqrt(p * (1 - p) * (1 / resamples + 1 / SCIPY_RESAMPLES))
    low_p = max(p - BAND_STANDARD_ERRORS * s, 0.0)
    high_p = min(p + BAND_STANDARD_ERRORS * s, 1.0)
    return {
        "resamples": resamples,
        "probabilities": [low_p, high_p],
        "values": [
            float(np.quantile(distribution, low_p, method="lower")),
            float(np.quantile(distribution, high_p, method="higher")),
        ],
    }


def bootstrap_case(name, d, seed):
    d = np.asarray(d, float)
    out = {"name": name, "differences": d.tolist(), "scipy_resamples": SCIPY_RESAMPLES}
    for label, statistic in (("mean", np.mean), ("median", np.median)):
        res = stats.bootstrap(
            (d,),
            lambda x, axis: statistic(x, axis=axis),
            vectorized=True,
            n_resamples=SCIPY_RESAMPLES,
            batch=1000,
            method="percentile",
            confidence_level=0.95,
            rng=np.random.default_rng(seed),
        )
        dist = res.bootstrap_distribution
        ci = res.confidence_interval
        out[label] = {
            "estimate": float(statistic(d)),
            "interval": [float(ci.low), float(ci.high)],
            "low_bands": [band(dist, TAIL, b) for b in TEST_RESAMPLES],
            "high_bands": [band(dist, 1 - TAIL, b) for b in TEST_RESAMPLES],
        }
    return out


def holm(p):
    """Holm's step-down adjusted p-values, in the order given."""
    p = np.asarray(p, float)
    m = p.size
    order = np.argsort(p, kind="stable")
    adjusted_sorted = np.minimum(1.0, np.maximum.accumulate((m - np.arange(m)) * p[order]))
    adjusted = np.empty(m)
    adjusted[order] = adjusted_sorted
    return adjusted


def main():
    os.makedirs(OUT, exist_ok=True)
    rng = np.random.default_rng(20240611)

    # Relative differences of realistic errors: log-normal errors of A, B's a log-normal
    # factor away; r is then continuous, in (-2, 2).
    def errors(n, shift, spread, heavy=False):
        a = np.exp(rng.normal(0.0, 1.0, n))
        noise = rng.standard_t(2.0, n) if heavy else rng.normal(0.0, 1.0, n)
        b = a * np.exp(shift + spread * noise)
        return a, b

    exact_small = relative_difference(*errors(20, 0.05, 0.2))
    exact_boundary = relative_difference(*errors(50, 0.02, 0.2))
    asymptotic_51 = relative_difference(*errors(51, 0.02, 0.2))
    # Rounded to 0.05: ties, and zeros where the rounding meets 0.
    ties_zeros = np.round(relative_difference(*errors(40, 0.03, 0.15)) / 0.05) * 0.05
    assert (ties_zeros == 0).sum() > 0
    permutation_small = np.array([0.0, 0.1, -0.1, 0.2, 0.2, 0.3, -0.05, 0.4, 0.4, 0.4, 0.25, -0.3])
    permutation_no_zero = np.array([0.1, 0.1, 0.2, 0.3, -0.15, 0.35, 0.5, 0.5, 0.6])
    heavy_1000 = relative_difference(*errors(1000, 0.01, 0.05, heavy=True))
    shifted_300 = relative_difference(*errors(300, 0.25, 0.3))
    # Failures as losses: -2 and +2 among the differences, many ties, n in 14..50.
    with_losses = np.concatenate([relative_difference(*errors(30, 0.05, 0.2)), [2.0] * 6, [-2.0] * 3])

    wilcoxon_cases = [
        wilcoxon_case("exact_small", exact_small),
        wilcoxon_case("exact_boundary", exact_boundary),
        wilcoxon_case("exact_one", [0.3]),
        wilcoxon_case("exact_all_negative", -np.abs(exact_small[:10])),
        wilcoxon_case("asymptotic_51", asymptotic_51),
        wilcoxon_case("ties_zeros", ties_zeros),
        wilcoxon_case("permutation_small", permutation_small),
        wilcoxon_case("permutation_no_zero", permutation_no_zero),
        wilcoxon_case("permutation_all_zero_but_one", [0.0, 0.0, 0.0, 0.5]),
        wilcoxon_case("heavy_1000", heavy_1000),
        wilcoxon_case("shifted_300", shifted_300),
        wilcoxon_case("with_losses", with_losses),
    ]
    paths = {c["path"] for c in wilcoxon_cases}
    assert paths == {"exact", "permutation", "asymptotic"}, paths

    bootstrap_cases = [
        bootstrap_case("exact_small", exact_small, 1),
        bootstrap_case("ties_zeros", ties_zeros, 2),
        bootstrap_case("heavy_1000", heavy_1000, 3),
        bootstrap_case("shifted_300", shifted_300, 4),
    ]

    holm_inputs = [
        rng.uniform(0.0, 0.2, 10).tolist(),
        [0.01, 0.04, 0.03, 0.005],
        [0.02, 0.02, 0.02, 0.5, 0.0],
        [0.3, 0.6, 0.9],
        [0.04],
        [1e-12, 1e-10, 0.049, 0.051, 1.0, 0.2, 0.012, 0.012],
    ]
    holm_cases = [{"p_values": p, "adjusted": holm(p).tolist()} for p in holm_inputs]

    # Two levels of errors with failures (None): A fails at some trials, B at others,
    # both at a few.
    levels = []
    for n, shift in ((60, 0.04), (45, 0.08)):
        a, b = errors(n, shift, 0.2)
        a_list, b_list = a.tolist(), b.tolist()
        for t in rng.choice(n, 6, replace=False):
            a_list[t] = None
        for t in rng.choice(n, 4, replace=False):
            b_list[t] = None
        a_list[n - 1] = b_list[n - 1] = None
        levels.append({"a": a_list, "b": b_list})
    shared, losses = [], []
    pairing = {"shared": 0, "only_first_failed": 0, "only_second_failed": 0, "both_failed": 0}
    for level in levels:
        for a, b in zip(level["a"], level["b"]):
            if a is not None and b is not None:
                pairing["shared"] += 1
                shared.append(float(relative_difference(a, b)))
            elif a is None and b is not None:
                pairing["only_first_failed"] += 1
                losses.append(-2.0)
            elif a is not None and b is None:
                pairing["only_second_failed"] += 1
                losses.append(2.0)
            else:
                pairing["both_failed"] += 1
    compare_case = {
        "levels": levels,
        "pairing": pairing,
        "shared_differences": shared,
        "mean": float(np.mean(shared)),
        "median": float(np.median(shared)),
        "p_value": float(stats.wilcoxon(shared).pvalue),
        "failures_as_losses_p_value": float(stats.wilcoxon(shared + losses).pvalue),
    }

    header = {"scipy": scipy.__version__, "numpy": np.__version__}
    for name, cases in (
        ("wilcoxon", wilcoxon_cases),
        ("bootstrap", bootstrap_cases),
        ("holm", holm_cases),
        ("compare", compare_case),
    ):
        with open(os.path.join(OUT, f"{name}.json"), "w") as f:
            json.dump({**header, "cases": cases}, f, indent=1, allow_nan=False)
            f.write("\n")


if __name__ == "__main__":
    main()
