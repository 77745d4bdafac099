"""A bystander beside hostile but legal load: one client's ST14 Steps per second for
8 s alone, then for 8 s under the load; printed as a table, with the slowest call.
Rounds alternate idle and loaded (`ROUNDS`, default 2). LOAD is `evaluates` (the
bystander steps 64 envs; two other connections each hold a 100,000-episode Evaluate
they never read: #51 item 2) or `resets` (the bystander steps one env; two other
connections reset 7 R520S envs in a loop with a legal but expensive config, a 1 s
control period on 0.5 ms physics steps, a 600 s pose timeout, 20 m to the pile:
#51 item 1).

  target/pyvenv/bin/python clients/python/bench_starvation.py [ROUNDS] [LOAD]

The server is the binary the package finds (`LOADER_GYM_BIN` to choose one); it is
started for each round and stopped after it."""

import sys
import threading
import time

import grpc

from loader_gym import Connection
from loadergym.v3 import loadergym_pb2 as pb
from loadergym.v3 import loadergym_pb2_grpc as pbg


def steps_per_second(stub, handle, envs, seconds=8.0):
    n, slowest, t0 = 0, 0.0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        t = time.perf_counter()
        try:
            stub.Step(pb.StepRequest(handle=handle, actions=[0.5] * envs), timeout=20)
            n += 1
        except grpc.RpcError:
            slowest = max(slowest, time.perf_counter() - t)
            break
        slowest = max(slowest, time.perf_counter() - t)
    return n / (time.perf_counter() - t0), slowest


def expensive_resets(address, stop):
    stub = pbg.LoaderGymStub(grpc.insecure_channel(address))
    overrides = pb.RevisionOverrides(alc_pose_timeout_s=600.0, physics_step_s=0.0005)
    cfg = pb.EnvConfig(machine="r520s", control_period_s=1.0, lip_to_toe_min_m=20.0, lip_to_toe_max_m=20.0, overrides=overrides)
    h = stub.CreateEnvs(pb.CreateEnvsRequest(config=cfg, num_envs=7)).handle
    seed = 0
    while not stop.is_set():
        seed += 1
        stub.Reset(pb.ResetRequest(handle=h, seed=seed), timeout=600)


def main():
    rounds = int(sys.argv[1]) if len(sys.argv) > 1 else 2
    load = sys.argv[2] if len(sys.argv) > 2 else "evaluates"
    envs = 64 if load == "evaluates" else 1
    print(f"bystander: {envs}-env Steps; load: {load}")
    print("| round | Steps/s alone | Steps/s under the load | ratio | slowest call [ms] |")
    print("|---|---|---|---|---|")
    for r in range(rounds):
        conn = Connection()
        try:
            stub = conn.stub
            h = stub.CreateEnvs(pb.CreateEnvsRequest(config=pb.EnvConfig(machine="st14"), num_envs=envs)).handle
            stub.Reset(pb.ResetRequest(handle=h, seed=1))
            idle, _ = steps_per_second(stub, h, envs)
            stop, chans, unread, threads = threading.Event(), [], [], []
            if load == "evaluates":
                chans = [grpc.insecure_channel(conn.address) for _ in range(2)]
                unread = [pbg.LoaderGymStub(c).Evaluate(pb.EvaluateRequest(machine="st14", policy="case3", seed=1, episodes=100_000)) for c in chans]
            else:
                threads = [threading.Thread(target=expensive_resets, args=(conn.address, stop), daemon=True) for _ in range(2)]
                for t in threads:
                    t.start()
            time.sleep(1.0)
            loaded, slowest = steps_per_second(stub, h, envs)
            print(f"| {r} | {idle:.0f} | {loaded:.0f} | {loaded / idle:.2f} | {slowest * 1e3:.0f} |", flush=True)
            stop.set()
            for s in unread:
                s.cancel()
            for c in chans:
                c.close()
        finally:
            conn.close()


if __name__ == "__main__":
    main()
