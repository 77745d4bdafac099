"""One dig through dm_env_rpc's own Python client (`pip install dm-env-rpc`): a
world on a local loader-gym server, joined through the upstream DmEnvAdaptor, dug
to its end by playing the ALC's command (the `baseline_action` observation).
`python clients/python/examples/dm_env_dig.py [MACHINE] [SEED]`."""

import sys

import grpc
from dm_env_rpc.v1 import connection, dm_env_adaptor, tensor_utils

import loader_gym


def main():
    machine = sys.argv[1] if len(sys.argv) > 1 else "r520s"
    seed = int(sys.argv[2]) if len(sys.argv) > 2 else 7
    server = loader_gym.Connection()  # a local loader-gym serve; any address works
    channel = grpc.insecure_channel(server.address)
    conn = connection.Connection(channel)
    env, world = dm_env_adaptor.create_and_join_world(
        conn,
        create_world_settings={"machine": tensor_utils.pack_tensor(machine)},
        join_world_settings={"seed": tensor_utils.pack_tensor(seed)},
    )
    t = env.reset()
    steps, ret = 0, 0.0
    while not t.last():
        # The dig task's one action; baseline_action lists the actions in uid order.
        t = env.step({"bucket_valve": t.observation["baseline_action"][0]})
        steps += 1
        ret += t.reward
    print(f"{machine}, seed {seed}: {steps} steps, return {ret:.3f}, last discount {t.discount}, world {world[:8]}...")
    env.close()
    conn.close()
    channel.close()
    server.close()


if __name__ == "__main__":
    main()
