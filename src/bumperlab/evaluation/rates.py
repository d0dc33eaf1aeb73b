"""True and false positive rates per rig item (thesis eq. 2.7, 2.8).

A positive test point in an occupied place is a true positive (Tp), in free
space a false negative (Fn); a negative test point in an occupied place is a
false positive (Fp), in free space a true negative (Tn)::

    TPR = Tp / (Tp + Fn),   FPR = Fp / (Fp + Tn)

``None`` where the denominator is 0 (CONTRACT: ``null``).
"""

from __future__ import annotations

from typing import Mapping, Sequence

import numpy as np



def rate(numerator: int, denominator: int) -> float | None:
    """A rate, ``None`` where it is undefined.

    Parameters
    ----------
    numerator, denominator : int
        Counts (e.g. Tp and Tp + Fn).

    Returns
    -------
    float or None
        ``numerator / denominator``; ``None`` when the denominator is 0.
    """
    return float(numerator) / float(denominator) if denominator else None


def confusion(names: Sequence[str], positive_item: np.ndarray, positive_occupied: np.ndarray,
              negative_item: np.ndarray, negative_occupied: np.ndarray) -> dict:
    """Tp, Fn, Fp, Tn, TPR and FPR per item.

    Parameters
    ----------
    names : sequence of str
        Item names; the item arrays index into it.
    positive_item, positive_occupied : (p,) int, (p,) bool
        Item of each positive test point, and whether the model holds it occupied.
    negative_item, negative_occupied : (q,) int, (q,) bool
        The same for the negative test points.

    Returns
    -------
    rows : dict of str to dict
        Per name ``{"tp", "fn", "fp", "tn": int, "tpr", "fpr": float or None}``,
        in the order of ``names``.
    """
    n = len(names)
    pi, po = np.asarray(positive_item, np.int64), np.asarray(positive_occupied, bool)
    ni, no = np.asarray(negative_item, np.int64), np.asarray(negative_occupied, bool)
    if pi.shape != po.shape or ni.shape != no.shape:
        raise ValueError("confusion: item and occupancy arrays must have the same length")
    outside = [a.size and (a.min() < 0 or a.max() >= n) for a in (pi, ni)]
    if any(outside):
        raise ValueError(f"confusion: item indices must lie in [0, {n})")
    tp = np.bincount(pi[po], minlength=n)
    fn = np.bincount(pi[~po], minlength=n)
    fp = np.bincount(ni[no], minlength=n)
    tn = np.bincount(ni[~no], minlength=n)
    return {name: {"tp": int(tp[k]), "fn": int(fn[k]), "fp": int(fp[k]), "tn": int(tn[k]),
                   "tpr": rate(tp[k], tp[k] + fn[k]), "fpr": rate(fp[k], fp[k] + tn[k])}
            for k, name in enumerate(names)}


def _mean_std(values: list, ddof: int) -> tuple[float | None, float | None]:
    v = np.array([x for x in values if x is not None], float)
    if not len(v):
        return None, None
    return float(v.mean()), (float(v.std(ddof=ddof)) if len(v) > ddof else 0.0)


def summarise(scenes: Sequence, *, ddof: int = 0) -> dict:
    """Mean and standard deviation of the rates over scenes, per item.

    Parameters
    ----------
    scenes : sequence
        One entry per scene: a CONTRACT ``objects`` block (mapping item name
        to a row with ``tpr`` and ``fpr``), or anything with a ``to_dict()``
        that returns one (a :class:`~bumperlab.evaluation.evaluate.SensorEvaluation`).
    ddof : int
        Delta degrees of freedom of the σ: 0 (default) the population σ, as
        ``bumperlab.campaign.summary``; 1 the sample σ (MATLAB's ``std``).

    Returns
    -------
    summary : dict of str to dict
        Per item, in order of first appearance: ``tpr_mean``, ``tpr_std``,
        ``fpr_mean``, ``fpr_std`` and ``n_scenes``. ``n_scenes`` counts the
        scenes that hold the item (placed it in view). Scenes where a rate is
        ``None`` (no test point of that kind) are left out of that rate's
        mean and σ; both are ``None`` when no scene defines the rate. With
        fewer than ``ddof + 1`` defined values the σ is 0.

    Examples
    --------
    >>> s = summarise([{"A": {"tpr": 1.0, "fpr": 0.0}}, {"A": {"tpr": 0.5, "fpr": None}}])
    >>> s["A"]["tpr_mean"], s["A"]["tpr_std"], s["A"]["fpr_mean"], s["A"]["n_scenes"]
    (0.75, 0.25, 0.0, 2)
    """
    if ddof not in (0, 1):
        raise ValueError(f"ddof: must be 0 or 1, got {ddof!r}")
    gathered: dict = {}
    for scene in scenes:      # loop over scenes (a handful)
        block = scene.to_dict() if hasattr(scene, "to_dict") else scene
        if not isinstance(block, Mapping):
            raise ValueError("summarise: each scene must be an 'objects' mapping of item rows")
        for name, row in block.items():
            g = gathered.setdefault(name, {"tpr": [], "fpr": []})
            g["tpr"].append(row.get("tpr"))
            g["fpr"].append(row.get("fpr"))
    out = {}
    for name, g in gathered.items():
        tm, ts = _mean_std(g["tpr"], ddof)
        fm, fs = _mean_std(g["fpr"], ddof)
        out[name] = {"tpr_mean": tm, "tpr_std": ts, "fpr_mean": fm, "fpr_std": fs,
                     "n_scenes": len(g["tpr"])}
    return out
