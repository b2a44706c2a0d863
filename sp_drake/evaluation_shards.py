"""A dataset split evaluated in shards of consecutive samples, one task per shard on an
`Executor` (local processes or Ray): the same per-image results, in the same order, as
one `evaluate` over the whole split."""

from sp_drake.errors import ConfigError
from sp_drake.evaluation import Evaluation, evaluate
from sp_drake.executor import Executor, TaskCost, run_tasks

SHARD_SIZE = 250  # samples per task: a few minutes of a learned model on one core
SHARD_COST = TaskCost(cpus=1, memory_mb=2000)


def _shard_state(method_name: str, options: dict, data: str, split: str,
                 threads: int) -> tuple:
    """Built once per worker: the method (a model loads once) and the dataset."""
    import torch

    from sp_drake.data.dataset import SPDataset
    from sp_drake.perception.methods import make_method

    torch.set_num_threads(threads)
    return make_method(method_name, **options), SPDataset(data, split)


def _evaluate_shard(state: tuple, job: tuple) -> tuple[int, Evaluation]:
    method, dataset = state
    start, stop, mode, n_examples = job
    return start, evaluate(method, (dataset.raw(i) for i in range(start, stop)), mode=mode,
                           n_examples=n_examples)


def evaluate_split(method_name: str, options: dict, data, split: str, *, n: int,
                   mode: str = "paper", n_examples: int = 8,
                   executor: Executor | None = None, shard_size: int = SHARD_SIZE,
                   progress: bool = False) -> Evaluation:
    """Score the first `n` samples of `split` with the method `make_method(method_name,
    **options)` builds; shards run on `executor` (default: in this process)."""
    from tqdm import tqdm

    from sp_drake.data.dataset import SPDataset

    executor = (executor or Executor()).check()
    size = len(SPDataset(data, split))
    if isinstance(n, bool) or not isinstance(n, int) or not 0 <= n <= size:
        raise ConfigError(f"evaluate {n!r} samples: expected an integer from 0 to the "
                          f"{size} samples of {data}'s {split} split")
    if isinstance(shard_size, bool) or not isinstance(shard_size, int) or shard_size < 1:
        raise ConfigError(f"shard_size {shard_size!r}: expected an integer >= 1")
    threads = executor.threads_per_task(SHARD_COST)
    jobs = [(start, min(n, start + shard_size), mode, n_examples)
            for start in range(0, n, shard_size)]
    shards = []
    with tqdm(total=n, desc=f"eval {method_name}", unit="img", disable=not progress) as bar:
        for job, shard in run_tasks(_evaluate_shard, jobs, executor=executor,
                                    setup=_shard_state,
                                    setup_args=(method_name, options, str(data), split,
                                                threads),
                                    cost=SHARD_COST):
            shards.append(shard)
            bar.update(job[1] - job[0])
    shards = [e for _, e in sorted(shards, key=lambda s: s[0])]
    first = shards[0] if shards else None
    merged = Evaluation(method=first.method if first else method_name, mode=mode,
                        threshold=first.threshold if first else 0.5)
    for e in shards:
        merged.results.extend(e.results)
        merged.examples.extend(e.examples)
    merged.examples = merged.examples[:n_examples]
    return merged
