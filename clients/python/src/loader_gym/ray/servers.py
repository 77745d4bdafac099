"""One `loader-gym serve` per Ray node, on that node's loopback, and the lookup that
gives a trial or env runner its own node's server.

- `NodeServer`: an actor pinned to one node (hard node affinity, no CPU taken) that
  starts the server as its child (`EmbeddedServer`: `--parent-pid` and
  `--exit-with-stdin`, so the server dies with the actor's process however that
  ends). Ray restarts the actor if its process dies (`max_restarts=-1`); a server
  that died under a live actor is restarted on the next lookup. Either way the
  replacement listens on a new port, and clients reconnect by looking up again.
- `_Registry`: one named actor that creates each node's server on the first lookup
  from that node (nodes that join later get theirs too) and answers with its
  address.
- `serve()`, called in the driver: creates the registry (owned by the driver's job,
  so the registry, the server actors and with them the servers end when the job
  ends, and nothing is left behind) and starts a server on every alive node.
- `node_address()` / `connection()`, called anywhere in the cluster: this node's
  server. Env steps and evaluations never leave the node; Ray moves only trials,
  weights and results between nodes."""

from __future__ import annotations

import asyncio
import os
import time

import ray
from ray.util.scheduling_strategies import NodeAffinitySchedulingStrategy

from ..connection import Connection, EmbeddedServer, find_binary

#: The Ray namespace of loader-gym's actors.
NAMESPACE = "loader_gym"
REGISTRY = "registry"


@ray.remote(num_cpus=0, max_restarts=-1, max_task_retries=-1)
class NodeServer:
    """A `loader-gym serve` on this node's loopback, a child of this actor's process."""

    def __init__(self, binary: str | None = None, shutdown_grace_s: float = 1.0):
        self._binary = binary or find_binary()
        self._grace = shutdown_grace_s
        self._server = None
        self.started = 0
        self._start()

    def _start(self):
        self._server = EmbeddedServer(self._binary, shutdown_grace_s=self._grace)
        self.started += 1

    def address(self) -> str:
        """The server's address, restarting the server first if it has died."""
        p = self._server.process
        if p is None or p.poll() is not None:
            self._server.stop()
            self._start()
        return self._server.address

    def info(self) -> dict:
        """Where this server runs: node, address, the server's and this actor's PIDs,
        and how many servers this actor process has started."""
        address = self.address()
        return {"node_id": ray.get_runtime_context().get_node_id(), "address": address, "pid": self._server.pid, "actor_pid": os.getpid(), "started": self.started}

    def stop(self):
        """Stops the server (it drains its sessions within its grace)."""
        self._server.stop()


@ray.remote(num_cpus=0, max_restarts=-1, max_task_retries=-1)
class _Registry:
    """The server actor of each node, created on the first lookup from that node.
    An async actor: a lookup waiting on one node's (re)starting server holds up no
    other node's lookup."""

    def __init__(self, binary: str | None, shutdown_grace_s: float):
        self._binary = binary
        self._grace = shutdown_grace_s
        self._servers: dict[str, ray.actor.ActorHandle] = {}

    def _server(self, node_id: str):
        actor = self._servers.get(node_id)
        if actor is None:
            strategy = NodeAffinitySchedulingStrategy(node_id=node_id, soft=False)
            actor = NodeServer.options(scheduling_strategy=strategy, name=f"server-{node_id}", namespace=NAMESPACE, get_if_exists=True).remote(self._binary, self._grace)
            self._servers[node_id] = actor
        return actor

    async def address(self, node_id: str) -> str:
        return await self._server(node_id).address.remote()

    def _prune(self):
        """Forgets the servers of nodes that have left the cluster (their actors
        cannot be restarted anywhere: they are pinned)."""
        alive = {n["NodeID"] for n in ray.nodes() if n["Alive"]}
        for node_id in [n for n in self._servers if n not in alive]:
            ray.kill(self._servers.pop(node_id), no_restart=True)

    async def servers(self) -> list[dict]:
        """The server of every node that has one, one per node."""
        self._prune()
        return list(await asyncio.gather(*[a.info.remote() for a in self._servers.values()]))

    async def actor(self, node_id: str):
        return self._server(node_id)

    async def stop(self):
        """Stops every server and ends their actors."""
        self._prune()
        actors = list(self._servers.values())
        self._servers.clear()
        await asyncio.gather(*[a.stop.remote() for a in actors])
        for a in actors:
            ray.kill(a, no_restart=True)


def _registry():
    try:
        return ray.get_actor(REGISTRY, namespace=NAMESPACE)
    except ValueError:
        raise RuntimeError("no loader-gym servers in this Ray cluster: call loader_gym.ray.serve() in the driver first") from None


class Servers:
    """The cluster's loader-gym servers, one per node (what `serve()` returns): a
    context manager that stops them all on exit."""

    def __init__(self, registry):
        self._registry = registry

    def info(self) -> list[dict]:
        """One dict per node's server (node_id, address, pid, actor_pid, started)."""
        return ray.get(self._registry.servers.remote())

    def actor(self, node_id: str):
        """The server actor of a node (for tests and operators)."""
        return ray.get(self._registry.actor.remote(node_id))

    def stop(self):
        """Stops every server and the registry; safe to call twice."""
        if self._registry is None:
            return
        registry, self._registry = self._registry, None
        ray.get(registry.stop.remote())
        ray.kill(registry, no_restart=True)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.stop()


def serve(binary: str | None = None, shutdown_grace_s: float = 1.0, timeout_s: float = 60.0) -> Servers:
    """Starts one server on every alive node of the connected Ray cluster (nodes that
    join later get theirs on their first lookup) and returns them. `binary`: the
    `loader-gym` executable on every node (default: each node's `find_binary()`:
    $LOADER_GYM_BIN, the one built into the installed package, the PATH)."""
    if not ray.is_initialized():
        raise RuntimeError("loader_gym.ray.serve(): connect to Ray first (ray.init())")
    registry = _Registry.options(name=REGISTRY, namespace=NAMESPACE, get_if_exists=True, lifetime=None).remote(binary, shutdown_grace_s)
    servers = Servers(registry)
    nodes = [n["NodeID"] for n in ray.nodes() if n["Alive"]]
    try:
        ray.get([registry.address.remote(n) for n in nodes], timeout=timeout_s)
    except BaseException:
        servers.stop()
        raise
    return servers


def node_address(timeout_s: float = 60.0) -> str:
    """The address of this node's server (started now if this node has none yet)."""
    node_id = ray.get_runtime_context().get_node_id()
    return ray.get(_registry().address.remote(node_id), timeout=timeout_s)


def connection(retries: int = 3, backoff_s: float = 0.5) -> Connection:
    """A connection to this node's server. A server found dead is replaced by its
    actor on the next lookup, so a failed connect looks up again (up to `retries`
    times)."""
    for attempt in range(retries):
        try:
            return Connection(node_address())
        except ConnectionError:
            time.sleep(backoff_s * (attempt + 1))
    return Connection(node_address())
