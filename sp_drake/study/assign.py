"""Which items a new participant ranks: the ones handed out least so far.

Giving each newcomer the `k` least-assigned items (ties broken at random) keeps every
image within one assignment of every other, whatever the number of participants, so each
image gets ranked by about the same number of people.
"""

import numpy as np


def balanced_assignment(item_ids: list[str], counts: dict[str, int], k: int,
                        rng: np.random.Generator) -> list[str]:
    """`k` distinct items with the fewest assignments in `counts`, in random order."""
    shuffled = [item_ids[i] for i in rng.permutation(len(item_ids))]
    least_first = sorted(shuffled, key=lambda item: counts.get(item, 0))  # stable: random ties
    chosen = least_first[:k]
    return [chosen[i] for i in rng.permutation(len(chosen))]


def participant_rng(seed: int, number: int) -> np.random.Generator:
    """The study's seed and the participant's number fix their items and their order."""
    return np.random.default_rng([seed, number])
