"""The figures of a preference study, from rankings of method labels (best first).

Every function takes answers as ``(participant, item, ranking)`` triples, each ranking a
permutation of the same methods. The interval of "% ranked best" resamples participants,
not answers: one person's answers are not independent of each other.
"""

import numpy as np


def _ranks(ranking, methods) -> np.ndarray:
    """1-based rank of each method (in `methods` order) in one ranking."""
    position = {m: i + 1 for i, m in enumerate(ranking)}
    return np.array([position[m] for m in methods], float)


def ranked_best(answers, methods, *, seed: int = 0, n_resamples: int = 1000) -> dict:
    """Per method: the share of answers ranking it first, and a 95% bootstrap interval
    over participants (None without answers)."""
    participants = sorted({p for p, _, _ in answers})
    if not participants:
        return {m: {"share": None, "ci95": None} for m in methods}
    row = {p: i for i, p in enumerate(participants)}
    firsts = np.zeros((len(participants), len(methods)))
    totals = np.zeros(len(participants))
    for p, _, ranking in answers:
        firsts[row[p], methods.index(ranking[0])] += 1
        totals[row[p]] += 1
    rng = np.random.default_rng(seed)
    draws = rng.integers(0, len(participants), (n_resamples, len(participants)))
    shares = firsts[draws].sum(axis=1) / totals[draws].sum(axis=1)[:, None]
    low, high = np.percentile(shares, [2.5, 97.5], axis=0)
    overall = firsts.sum(axis=0) / totals.sum()
    return {m: {"share": float(overall[j]), "ci95": [float(low[j]), float(high[j])]}
            for j, m in enumerate(methods)}


def mean_ranks(answers, methods) -> dict:
    """Per method: its mean rank (1 = most preferred), None without answers."""
    if not answers:
        return {m: None for m in methods}
    ranks = np.mean([_ranks(r, methods) for _, _, r in answers], axis=0)
    return {m: float(ranks[j]) for j, m in enumerate(methods)}


def win_matrix(answers, methods) -> list[list[float | None]]:
    """[i][j]: the share of answers ranking method i above method j (None on the
    diagonal and without answers)."""
    m = len(methods)
    wins = np.zeros((m, m))
    for _, _, ranking in answers:
        r = _ranks(ranking, methods)
        wins += r[:, None] < r[None, :]
    n = len(answers)
    return [[None if i == j or n == 0 else float(wins[i, j] / n) for j in range(m)]
            for i in range(m)]


def plackett_luce(answers, methods, *, iterations: int = 2000, tol: float = 1e-10) -> dict:
    """Plackett–Luce worths, normalised to sum to 1 (the chance of being ranked first
    among all methods), by Hunter's MM algorithm with a Gamma(2, 1) prior on each worth:
    one pseudo-win keeps a method that is always first (or last) at a finite score."""
    if not answers:
        return {m: None for m in methods}
    orders = np.array([[methods.index(x) for x in ranking] for _, _, ranking in answers])
    n = len(methods)
    chosen = np.bincount(orders[:, :-1].ravel(), minlength=n).astype(float)
    stage_of_position = np.minimum(np.arange(n), n - 2)  # the last is in the last stage
    worth = np.ones(n)
    for _ in range(iterations):
        tails = np.cumsum(worth[orders][:, ::-1], axis=1)[:, ::-1]  # worth left at stage t
        inverse = np.cumsum(1.0 / tails[:, :-1], axis=1)  # stage t holds orders[:, t:]
        denominator = np.bincount(orders.ravel(), minlength=n,
                                  weights=inverse[:, stage_of_position].ravel())
        new = (chosen + 1.0) / (denominator + 1.0)
        converged = np.max(np.abs(new - worth)) < tol * np.max(new)
        worth = new
        if converged:
            break
    worth = worth / worth.sum()
    return {m: float(worth[j]) for j, m in enumerate(methods)}


def _kendall_w(rank_rows: np.ndarray) -> float:
    """W of n raters (rows) ranking m things (columns) without ties."""
    n, m = rank_rows.shape
    sums = rank_rows.sum(axis=0)
    s = float(((sums - n * (m + 1) / 2) ** 2).sum())
    return 12 * s / (n ** 2 * (m ** 3 - m))


def kendalls_w(answers, methods) -> dict:
    """Agreement between participants, Kendall's W (0 = none, 1 = all rank alike):
    ``per_image`` is the mean W over the images ranked by two or more people (``images``
    counts them); ``overall`` treats every answer as one rater of the methods."""
    by_item: dict[str, list[np.ndarray]] = {}
    for _, item, ranking in answers:
        by_item.setdefault(item, []).append(_ranks(ranking, methods))
    per_image = [_kendall_w(np.array(rows)) for rows in by_item.values() if len(rows) >= 2]
    overall = (_kendall_w(np.array([_ranks(r, methods) for _, _, r in answers]))
               if len(answers) >= 2 else None)
    return {"per_image": float(np.mean(per_image)) if per_image else None,
            "images": len(per_image), "overall": overall}
