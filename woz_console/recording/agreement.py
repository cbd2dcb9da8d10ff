"""System vs expert coder, as the paper's Table IV: % matches, Cohen's kappa with its Landis & Koch band, confusion matrix."""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass
from typing import Sequence

# Landis & Koch (1977), "The measurement of observer agreement for categorical data",
# Biometrics 33(1):159-174 — the bands the paper cites [22] for "substantial" (kappa 0.80).
# (upper bound inclusive, name); kappa < 0 is "poor".
LANDIS_KOCH_BANDS: tuple[tuple[float, str], ...] = (
    (0.20, "slight"), (0.40, "fair"), (0.60, "moderate"), (0.80, "substantial"), (1.00, "almost perfect"))

LEVELS = ("I", "II", "III", "IV")
FINER = tuple(str(i) for i in range(1, 13))


@dataclass(frozen=True)
class KappaResult:
    """Cohen's kappa of two raters over the same items.

    kappa is None when undefined, with the reason: no items, or the degenerate case where both
    raters put every item in the same single class (expected agreement p_e = 1, so
    kappa = (p_o - p_e) / (1 - p_e) = 0/0). We report it as undefined, not as 1 or 0: the data
    cannot show whether the raters can tell classes apart. p_observed is still reported.
    """

    kappa: float | None
    p_observed: float
    p_expected: float
    n: int
    reason: str = ""

    @property
    def band(self) -> str:
        return landis_koch_band(self.kappa)


def landis_koch_band(kappa: float | None) -> str:
    """Landis & Koch's name for a kappa, judged at two decimals (as kappas are reported)."""
    if kappa is None:
        return "undefined"
    k = round(kappa, 2)
    if k < 0:
        return "poor"
    for upper, name in LANDIS_KOCH_BANDS:
        if k <= upper:
            return name
    return LANDIS_KOCH_BANDS[-1][1]


def cohens_kappa(a: Sequence[str], b: Sequence[str]) -> KappaResult:
    """kappa = (p_o - p_e) / (1 - p_e), p_e = sum over classes of p_a(k) * p_b(k) (Cohen 1960)."""
    if len(a) != len(b):
        raise ValueError(f"raters rated different numbers of items ({len(a)} vs {len(b)})")
    n = len(a)
    if n == 0:
        return KappaResult(None, 0.0, 0.0, 0, "no items to compare")
    p_o = sum(x == y for x, y in zip(a, b)) / n
    ca, cb = Counter(a), Counter(b)
    p_e = sum(ca[k] * cb[k] for k in set(ca) | set(cb)) / (n * n)
    if p_e >= 1.0 - 1e-12:
        only = next(iter(ca))
        return KappaResult(None, p_o, p_e, n,
                           f"undefined: both raters put all {n} item(s) in class {only!r} "
                           f"(observed agreement {100 * p_o:.0f} %)")
    return KappaResult((p_o - p_e) / (1.0 - p_e), p_o, p_e, n)


def confusion_matrix(system: Sequence[str], coder: Sequence[str],
                     categories: Sequence[str]) -> list[list[int]]:
    """counts[i][j] = items the system put in categories[i] and the coder in categories[j]."""
    pos = {c: i for i, c in enumerate(categories)}
    m = [[0] * len(categories) for _ in categories]
    for s, c in zip(system, coder):
        m[pos[s]][pos[c]] += 1
    return m


@dataclass(frozen=True)
class AgreementTable:
    """Table IV for one or more sessions (system = woz-console, baseline = the expert coder)."""

    n: int
    level_pct: float
    finer_pct: float
    kappa_level: KappaResult
    kappa_finer: KappaResult
    categories: tuple[str, ...]
    confusion: tuple[tuple[int, ...], ...]
    balance_system: dict[str, int]
    balance_coder: dict[str, int]
    sessions: int = 1

    def format(self) -> str:
        k, kf = self.kappa_level, self.kappa_finer
        lines = [
            f"TABLE IV: system vs expert coder ({self.n} static poses, {self.sessions} session(s))",
            "",
            f"  {'':28s} {'level':>8s} {'finer':>8s}",
            f"  {'classification rate':28s} {self.level_pct:7.1f}% {self.finer_pct:7.1f}%",
            f"  {'Cohen kappa':28s} {_fmt_k(k):>8s} {_fmt_k(kf):>8s}",
            f"  {'Landis & Koch':28s} {k.band:>8s} {kf.band:>8s}" if len(k.band) <= 8 and len(kf.band) <= 8
            else f"  Landis & Koch: level {k.band}, finer {kf.band}",
            "  (paper, Table IV: 89 % level, 86 % finer, kappa 0.80 'substantial')",
        ]
        for r in (k, kf):
            if r.reason:
                lines.append(f"  note: {r.reason}")
        lines += ["", "  confusion matrix (rows: system, columns: coder), level:"]
        width = max(5, *(len(c) for c in self.categories))
        lines.append("  " + " " * (width + 1) + " ".join(f"{c:>{width}s}" for c in self.categories))
        for c, row in zip(self.categories, self.confusion):
            lines.append(f"  {c:>{width}s} " + " ".join(f"{v:>{width}d}" for v in row))
        lines += ["", "  class balance (level: system / coder):"]
        for c in self.categories:
            s, d = self.balance_system.get(c, 0), self.balance_coder.get(c, 0)
            lines.append(f"    {c:>7s}: {s:4d} ({_pct(s, self.n)}) / {d:4d} ({_pct(d, self.n)})")
        return "\n".join(lines)


def _fmt_k(k: KappaResult) -> str:
    return "n/a" if k.kappa is None else f"{k.kappa:.2f}"


def _pct(x: int, n: int) -> str:
    return f"{100.0 * x / n:5.1f} %" if n else "  -  "


def agreement_table(system_level: Sequence[str], system_finer: Sequence[int | None],
                    coder_level: Sequence[str], coder_finer: Sequence[int], *,
                    sessions: int = 1) -> AgreementTable:
    """Build Table IV. A system level of UNKNOWN (no classification) counts as a mismatch and
    appears as its own row of the confusion matrix; its finer value as "UNKNOWN" too."""
    n = len(system_level)
    if not (len(system_finer) == len(coder_level) == len(coder_finer) == n):
        raise ValueError("agreement_table: all four columns must have the same length")
    sf = [str(f) if f is not None else "UNKNOWN" for f in system_finer]
    cf = [str(f) for f in coder_finer]
    cats = list(LEVELS) + sorted({s for s in system_level if s not in LEVELS} |
                                 {c for c in coder_level if c not in LEVELS})
    lm = sum(s == c for s, c in zip(system_level, coder_level))
    fm = sum(s == c for s, c in zip(sf, cf))
    return AgreementTable(
        n=n, level_pct=100.0 * lm / n if n else 0.0, finer_pct=100.0 * fm / n if n else 0.0,
        kappa_level=cohens_kappa(list(system_level), list(coder_level)),
        kappa_finer=cohens_kappa(sf, cf), categories=tuple(cats),
        confusion=tuple(tuple(r) for r in confusion_matrix(system_level, coder_level, cats)),
        balance_system=dict(Counter(system_level)), balance_coder=dict(Counter(coder_level)),
        sessions=sessions)
