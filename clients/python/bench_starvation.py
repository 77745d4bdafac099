"""A bystander beside Evaluates nobody reads (#51 item 2): one client's 64-env ST14
Steps per second for 8 s alone, then for 8 s while two other connections each hold
a 100,000-episode Evaluate they never read; printed as a table, with the slowest
call. Rounds alternate idle and loaded (`ROUNDS`, default 2).

  target/pyvenv/bin/python clients/python/bench_starvation.py [ROUNDS]

The server is the binary the package finds (`LOADER_GYM_BIN` to choose one); it is
started for each round and stopped after it."""

import sys
import time

import grpc

from loader_gym import Connection
from loadergym.v3 import loadergym_pb2 as pb
from loadergym.v3 import loadergym_pb2_grpc as pbg


def steps_per_second(stub, handle, seconds=8.0):
    n, slowest, t0 = 0, 0.0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        t = time.perf_counter()
        try:
            stub.Step(pb.StepRequest(handle=handle, actions=[0.5] * 64), timeout=20)
            n += 1
        except grpc.RpcError:
            slowest = max(slowest, time.perf_counter() - t)
            break
        slowest = max(slowest, time.perf_counter() - t)
    return n / (time.perf_counter() - t0), slowest


def main():
    rounds = int(sys.argv[1]) if len(sys.argv) > 1 else 2
    print("| round | Steps/s alone | Steps/s beside two unread Evaluates | ratio | slowest call [ms] |")
    print("|---|---|---|---|---|")
    for r in range(rounds):
        conn = Connection()
        try:
            stub = conn.stub
            h = stub.CreateEnvs(pb.CreateEnvsRequest(config=pb.EnvConfig(machine="st14"), num_envs=64)).handle
            stub.Reset(pb.ResetRequest(handle=h, seed=1))
            idle, _ = steps_per_second(stub, h)
            chans = [grpc.insecure_channel(conn.address) for _ in range(2)]
            unread = [pbg.LoaderGymStub(c).Evaluate(pb.EvaluateRequest(machine="st14", policy="case3", seed=1, episodes=100_000)) for c in chans]
            time.sleep(1.0)
            loaded, slowest = steps_per_second(stub, h)
            print(f"| {r} | {idle:.0f} | {loaded:.0f} | {loaded / idle:.2f} | {slowest * 1e3:.0f} |", flush=True)
            for s in unread:
                s.cancel()
            for c in chans:
                c.close()
        finally:
            conn.close()


if __name__ == "__main__":
    main()
