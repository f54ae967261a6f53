"""Ray, the engine the tuner's trials run on: a local Ray on this machine by default, a cluster by its address.

Ray is the ``ray`` optional extra (``pip install -e ".[ray]"``). :func:`connect` starts a local Ray
(no setup) or joins a running cluster (``ray start --head`` on one node, ``ray start --address``
on the others, the project installed on every node); :func:`pinned_here` places an actor on the
driver's own node, where the files it writes live.
"""

from __future__ import annotations

from typing import Any

#: How a user gets Ray.
INSTALL_HINT = 'pip install -e ".[ray]"'
#: ``--address``'s value for a Ray started by the script on this machine.
LOCAL = "local"


def require_ray() -> Any:
    """The ``ray`` module; a ``SystemExit`` saying how to install it when it is missing."""
    try:
        import ray
    except ImportError:
        raise SystemExit(f"this needs Ray, the 'ray' optional extra: {INSTALL_HINT}") from None
    return ray


def connect(address: str = LOCAL, num_cpus: int | None = None) -> Any:
    """Join Ray (once per process) and return the ``ray`` module.

    :param address: :data:`LOCAL` starts a Ray on this machine for this process (it ends with it);
        ``auto`` joins the cluster this machine is a node of; ``ray://host:10001`` or ``host:6379``
        joins that cluster
    :param num_cpus: the CPUs a local Ray offers (default: all of this machine's); not used with a cluster
    """
    ray = require_ray()
    if ray.is_initialized():
        return ray
    if not isinstance(address, str) or not address:
        raise ValueError(f"address must be {LOCAL!r}, 'auto' or a cluster's address, got {address!r}")
    if address == LOCAL:
        ray.init(num_cpus=num_cpus, include_dashboard=False, configure_logging=False, log_to_driver=True)
    else:
        ray.init(address=address, configure_logging=False, log_to_driver=True)
    return ray


def pinned_here() -> Any:
    """A scheduling strategy that runs an actor on the node of the calling process (not elsewhere)."""
    ray = require_ray()
    from ray.util.scheduling_strategies import NodeAffinitySchedulingStrategy

    return NodeAffinitySchedulingStrategy(node_id=ray.get_runtime_context().get_node_id(), soft=False)


def cluster_cpus() -> int:
    """The CPUs of the Ray this process is connected to (all nodes)."""
    ray = require_ray()
    return int(ray.cluster_resources().get("CPU", 0))


#: Seconds one wait for a finished task blocks before it returns to Python, where a Ctrl-C is handled.
WAIT_POLL_S = 1.0


def wait_one(refs: list[Any]) -> Any:
    """The first of ``refs`` to finish (``ray.wait`` for one), waited for in :data:`WAIT_POLL_S`
    slices: a single ``ray.wait`` without a timeout blocks inside Ray's C++ core, where the
    driver's Ctrl-C may go unheard until a task finishes."""
    import ray

    while True:
        done, _ = ray.wait(refs, num_returns=1, timeout=WAIT_POLL_S)
        if done:
            return done[0]
