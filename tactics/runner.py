"""The runner: independent jobs (batches of matches, training runs) in this process, on a local Ray, or on a cluster.

A job is a module-level function and its arguments; it carries its own seeds, so its result does not depend on
where, when or next to what it runs, and `run_jobs` returns results in the jobs' order. One worker and no
address run the jobs here, one after another. More workers start Ray on this machine with that many CPUs;
an address ("host:port" of a running cluster's head, or "auto") joins that cluster, whose every node needs
this project installed (`pip install -e .` as in the README). Each job is one Ray task of one CPU; a task
whose worker dies (killed, out of memory, a lost node) is run again from the start, up to `RETRIES` times,
with the same arguments and so the same seed. An exception raised by the job itself is not retried: it is
a bug or bad input, and it is raised here.
"""

from __future__ import annotations

import socket
import sys
from collections.abc import Callable, Sequence

from tqdm import tqdm

RETRIES = 3  # reruns of a task whose worker died


def check_workers(workers: int) -> int:
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ValueError(f"--workers must be a positive integer, got {workers!r}")
    return workers


def check_ray_address(address: str | None, timeout_s: float = 5.0) -> str | None:
    """The address if a Ray head answers there (a TCP connect to host:port), else a ValueError saying so;
    None and "auto" pass through (auto finds a cluster started on this machine, or fails in Ray's words)."""
    if address is None or address == "auto":
        return address
    host, sep, port = address.rpartition(":")
    if not sep or not host or not port.isdigit():
        raise ValueError(f"--ray-address must be host:port (a Ray head's GCS address) or auto, got {address!r}")
    try:
        socket.create_connection((host, int(port)), timeout=timeout_s).close()
    except OSError as err:
        raise ValueError(f"--ray-address {address}: no Ray head answers there ({err})") from err
    return address


def start_ray(workers: int, address: str | None):
    """ray.init for `run_jobs` (once per process); says where the workers' logs go."""
    import ray

    if ray.is_initialized():
        return ray
    if address is None:
        context = ray.init(num_cpus=workers, include_dashboard=False, log_to_driver=False,
                           configure_logging=False)
        where = f"a local Ray with {workers} CPUs"
    else:
        context = ray.init(address=address, log_to_driver=False, configure_logging=False)
        where = f"the Ray cluster at {address} ({ray.cluster_resources().get('CPU', 0):.0f} CPUs)"
    print(f"Runner: {where}; worker logs in {context.address_info['session_dir']}/logs "
          "(on each node of a cluster)", file=sys.stderr)
    return ray


def run_jobs(job: Callable, args: Sequence[tuple], workers: int = 1, address: str | None = None,
             desc: str = "jobs", unit: str = "job", progress: bool = True) -> list:
    """[job(*a) for a in args], in that order: here for one worker and no address, else as Ray tasks."""
    check_workers(workers)
    bar = tqdm(total=len(args), desc=desc, unit=unit, disable=not progress, file=sys.stderr)
    if workers == 1 and address is None:
        results = []
        for a in args:
            results.append(job(*a))
            bar.update()
        bar.close()
        return results
    ray = start_ray(workers, address)
    task = ray.remote(num_cpus=1, max_retries=RETRIES, retry_exceptions=False)(job)
    refs = [task.remote(*a) for a in args]
    pending = list(refs)
    while pending:
        done, pending = ray.wait(pending, num_returns=1)
        bar.update(len(done))
    bar.close()
    return ray.get(refs)
