"""The executor seam with local processes: the same results in process and in a pool,
state built once per worker, failures recorded without stopping the batch, a worker
killed with SIGKILL retried, and workers that die with a batch killed with SIGKILL."""

import os
import signal
import subprocess
import sys
import time

import pytest

from sp_drake.errors import ConfigError, SPError
from sp_drake.executor import Executor, TaskCost, run_tasks


def square(_, job):
    return job * job


def pid_state():
    return os.getpid()


def report_state(state, job):
    return state, os.getpid()


def fail_on_three(_, job):
    if job == 3:
        raise ValueError("three is refused")
    return job


def die_once(_, job):
    """SIGKILL its own worker the first time it sees job 2 (a marker file says so)."""
    value, marker = job
    if value == 2 and not os.path.exists(marker):
        open(marker, "w").close()
        os.kill(os.getpid(), signal.SIGKILL)
    return value


def always_die(_, job):
    os.kill(os.getpid(), signal.SIGKILL)


@pytest.mark.parametrize("workers", [1, 2])
def test_every_job_runs_once_in_process_and_in_a_pool(workers):
    done = list(run_tasks(square, range(7), executor=Executor(workers=workers)))
    assert sorted(done) == [(j, j * j) for j in range(7)]


def test_setup_is_built_once_per_worker_process():
    seen = [r for _, r in run_tasks(report_state, range(6), setup=pid_state,
                                    executor=Executor(workers=2))]
    assert all(state == pid for state, pid in seen)  # each task saw its own worker's state
    assert os.getpid() not in {pid for _, pid in seen}


@pytest.mark.parametrize("workers", [1, 2])
def test_a_failing_task_is_recorded_and_the_batch_goes_on(workers):
    failed = []
    done = list(run_tasks(fail_on_three, range(5), executor=Executor(workers=workers),
                          on_failure=lambda job, reason: failed.append((job, reason))))
    assert sorted(j for j, _ in done) == [0, 1, 2, 4]
    assert failed == [(3, "ValueError: three is refused")]
    with pytest.raises(SPError, match="1 of 5 tasks failed; the first: ValueError"):
        list(run_tasks(fail_on_three, range(5), executor=Executor(workers=workers)))


def test_a_killed_worker_is_retried(tmp_path):
    marker = str(tmp_path / "killed")
    done = list(run_tasks(die_once, [(v, marker) for v in range(5)],
                          executor=Executor(workers=2)))
    assert os.path.exists(marker)  # a worker really died
    assert sorted(j[0] for j, _ in done) == list(range(5))


def test_a_task_that_always_kills_its_worker_fails_after_its_retries():
    failed = []
    done = list(run_tasks(always_die, [0], executor=Executor(workers=2, max_retries=1),
                          on_failure=lambda job, reason: failed.append(reason)))
    assert done == [] and failed == ["worker lost 2 times"]


def test_a_task_gets_the_threads_of_its_share_of_the_cores():
    cores = os.cpu_count()
    assert Executor(workers=1).threads_per_task(TaskCost()) == cores
    assert Executor(workers=cores * 2).threads_per_task(TaskCost()) == 1
    assert Executor(kind="ray", workers=1).threads_per_task(TaskCost(cpus=2)) == 2


@pytest.mark.parametrize("executor, message", [
    (Executor(kind="spark"), "expected one of local, ray"),
    (Executor(workers=0), "workers 0"),
    (Executor(max_retries=-1), "max_retries -1"),
    (Executor(address="ray://head:10001"), "for the ray executor")])
def test_bad_executors_are_refused(executor, message):
    with pytest.raises(ConfigError, match=message):
        list(run_tasks(square, [1], executor=executor))


def test_an_evaluation_in_shards_is_the_evaluation_in_one_go(tiny_dataset):
    from sp_drake.data.dataset import SPDataset
    from sp_drake.evaluation import evaluate
    from sp_drake.evaluation_shards import evaluate_split
    from sp_drake.perception.methods import make_method

    root, _ = tiny_dataset
    dataset = SPDataset(root, "train")
    whole = evaluate(make_method("random", seed=3), (dataset.raw(i)
                                                     for i in range(len(dataset))))
    sharded = evaluate_split("random", {"seed": 3}, root, "train", n=len(dataset),
                             shard_size=2, executor=Executor(workers=2))

    def scores(e):  # repr: NaN (an undefined figure) equals NaN
        return [repr((r.sample_id, r.target, r.surfaces, r.receptacles)) for r in e.results]

    assert len(dataset) > 2 and scores(sharded) == scores(whole)
    assert [x.sample_id for x in sharded.examples] == [x.sample_id for x in whole.examples]
    for n, shard_size in ((len(dataset) + 1, 2), (-1, 2), (2, 0)):
        with pytest.raises(ConfigError, match="expected an integer"):
            evaluate_split("random", {}, root, "train", n=n, shard_size=shard_size)


def _pid(state, job) -> int:
    return os.getpid()


def test_workers_are_replaced_after_their_task_limit():
    pids = [r for _, r in run_tasks(_pid, range(6), executor=Executor(workers=1),
                                    cost=TaskCost(max_per_worker=2))]
    assert len(set(pids)) == 3 and os.getpid() not in pids
    same = [r for _, r in run_tasks(_pid, range(3), executor=Executor(workers=1))]
    assert set(same) == {os.getpid()}  # no limit, one worker: in this process


BATCH_THAT_HANGS = """
import os, sys, time
from sp_drake.executor import Executor, run_tasks

def hang(_, job):
    with open(os.path.join(sys.argv[1], f"worker-{os.getpid()}"), "w"):
        pass
    time.sleep(60)

if __name__ == "__main__":
    list(run_tasks(hang, range(2), executor=Executor(workers=2)))
"""


def _alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().split(")")[-1].split()[0] != "Z"
    except FileNotFoundError:
        return False


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="parent-death signal")
def test_workers_die_with_a_batch_killed_with_sigkill(tmp_path):
    script = tmp_path / "batch.py"  # a file: spawned workers import the task from it
    script.write_text(BATCH_THAT_HANGS)
    batch = subprocess.Popen([sys.executable, str(script), str(tmp_path)])
    try:
        deadline = time.monotonic() + 60
        while len(list(tmp_path.glob("worker-*"))) < 2 and time.monotonic() < deadline:
            time.sleep(0.1)
        workers = [int(p.name.split("-")[1]) for p in tmp_path.glob("worker-*")]
        assert len(workers) == 2 and all(_alive(pid) for pid in workers)
        batch.kill()
        batch.wait()
        deadline = time.monotonic() + 10
        while any(_alive(pid) for pid in workers) and time.monotonic() < deadline:
            time.sleep(0.1)
        assert not any(_alive(pid) for pid in workers)
    finally:
        batch.kill()
        for p in tmp_path.glob("worker-*"):
            try:
                os.kill(int(p.name.split("-")[1]), signal.SIGKILL)
            except ProcessLookupError:
                pass
