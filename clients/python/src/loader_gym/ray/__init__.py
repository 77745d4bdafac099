"""loader-gym on a Ray cluster (`pip install ./clients/python[ray]`): one server per
node on its loopback, owned by a Ray actor pinned to that node; Tune trials and
RLlib env runners use their own node's server, so env steps never cross the network.

In the driver, after `ray.init()`:

    servers = loader_gym.ray.serve()        # one `loader-gym serve` per node
    tuner = tune.Tuner(loader_gym.ray.trainable(policy="case3", episodes=10), ...)
    ...
    servers.stop()                           # or `with loader_gym.ray.serve():`

RLlib: `loader_gym.ray.register_rllib()` registers the env creator as "loader_gym"
(`config.environment("loader_gym", env_config={"env_id": ..., ...})` with
`gym_env_vectorize_mode="vector_entry_point"`: one batched handle per env runner)."""

try:
    import ray as _ray  # noqa: F401
except ImportError as e:  # pragma: no cover - depends on the install
    raise ImportError("loader_gym.ray needs Ray: pip install './clients/python[ray]' (ray[tune])") from e

from .rllib import ENV_NAME, SeedByRunner, make_env, register_rllib
from .servers import NAMESPACE, NodeServer, Servers, connection, node_address, serve
from .tune import METRICS, summary, trainable

__all__ = ["ENV_NAME", "METRICS", "NAMESPACE", "NodeServer", "SeedByRunner", "Servers", "connection", "make_env", "node_address", "register_rllib", "serve", "summary", "trainable"]
