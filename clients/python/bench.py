"""Env-steps per second from Python over gRPC: one env, vector envs of 16, 64 and 256
(ST14 dig task; the 256 also with the current ids' settings; the R520S's 256 with its
v5 and v6 ids' settings) and the SB3 VecEnv
adapter over 256, in alternating rounds; the 256-env vector env following the ALC
with the v3 ids' settings against the v4 ids' (free-air steps) in alternating
rounds; a PPO-shaped loop (a policy forward pass of about 1 ms per batch between
steps, on the CPU and on an accelerator, whose actions explore as a new policy's
do) with synchronous steps against
EnvPool-style asynchronous ones over 2 and 3 times the batch's envs, in alternating
rounds, with the best an overlap of the synchronous loop's costs could give on this
host's cores; then the time of
one rgb_array frame (`env.render()`, the Render RPC and the array) mid-dig, median
and range over 5 rounds of 50 frames; then what a connection costs: to a running
server, and with an embedded server started and stopped (alternating, median and
range of 30 each); last, one env's step with the client and its server where the
kernel puts them against both kept to one core (two child processes, alternating
rounds).
`python clients/python/bench.py [ADDRESS]`."""

import os

# The stand-in policy's matrix products on one thread, as a learner pinned to a core.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import sys  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

from loader_gym import Connection, LoaderGymEnv, LoaderGymVectorEnv, SB3VecEnv


def rate(step, n_envs, seconds=3.0):
    step()
    t0, k = time.perf_counter(), 0
    while time.perf_counter() - t0 < seconds:
        step()
        k += 1
    return k * n_envs / (time.perf_counter() - t0)


def spread(values, fmt="{:,.0f}"):
    """Median (min-max) of a sample, each formatted with `fmt`."""
    v = sorted(values)
    return f"{fmt.format(v[len(v) // 2])} ({fmt.format(v[0])}-{fmt.format(v[-1])})"


def rounds_table(heading, rows, ratio_name, ratios, fmt="{:,.0f}"):
    """A table of (name, per-round values) rows under `heading` (its two column
    titles, `|`-separated), and the median of the per-round ratios last."""
    print(f"\n| {heading} |")
    print("|---|---|")
    for name, r in rows:
        print(f"| {name} | {spread(r, fmt)} |")
    print(f"| {ratio_name}, median of per-round ratios | {spread(ratios, '{:.2f}')} |")


def connect_costs(address, rounds=30):
    """ms per Connection to the running server (connect, GetServerInfo, close) and per
    embedded server (start, connect, stop), alternating."""
    running, embedded = [], []
    for _ in range(rounds):
        t0 = time.perf_counter()
        Connection(address).close()
        running.append((time.perf_counter() - t0) * 1e3)
        t0 = time.perf_counter()
        Connection().close()
        embedded.append((time.perf_counter() - t0) * 1e3)
    print("\n| connection | ms, median (min-max) |")
    print("|---|---|")
    for name, r in (("to a running server", running), ("embedded server started and stopped", embedded)):
        r.sort()
        print(f"| {name} | {r[len(r) // 2]:.1f} ({r[0]:.1f}-{r[-1]:.1f}) |")


def by_version(address, n=256, rounds=7, seconds=2.0):
    """The n-env vector env with the v3 and the v4 ids' settings, alternating rounds,
    each env stepped with the ALC's own command (`info["baseline_action"]`), so its
    episodes dig, break out and weigh as the study's controller does."""
    envs = {name: LoaderGymVectorEnv(n, "st14", address=address, **settings) for name, settings in (("revision 3", {"revision": 3}), ("revision 4", {"revision": 4}))}
    acts = {name: v.reset(seed=1)[1]["baseline_action"] for name, v in envs.items()}
    rates = {name: [] for name in envs}

    def follow(name):
        acts[name] = envs[name].step(acts[name])[4]["baseline_action"]

    for _ in range(rounds):
        for name in envs:
            rates[name].append(rate(lambda: follow(name), n, seconds))
    for v in envs.values():
        v.close()
    rounds_table(
        f"{n}-env vector env following the ALC, {rounds} alternating rounds | env-steps/s, median (min-max)",
        [(f"{name} settings", r) for name, r in rates.items()],
        "v4 / v3",
        [b / a for a, b in zip(rates["v3"], rates["v4"])],
    )


def latency_child(pin: bool, steps: int = 1500):
    """One env on an embedded server, stepped `steps` times per line read from stdin,
    printing each round's p50 [us]. With `pin`, this process (and so the server it
    starts, and every thread either starts) keeps to CPU 0."""
    if pin:
        os.sched_setaffinity(0, {0})
    conn = Connection()
    env = LoaderGymEnv("st14", address=conn.address, episode_time_limit_s=3600.0)
    env.reset(seed=1)
    a = np.array([0.3], dtype=np.float32)
    print("ready", flush=True)
    for _ in sys.stdin:
        ts = []
        for _ in range(steps):
            t0 = time.perf_counter()
            _, _, term, trunc, _ = env.step(a)
            ts.append(time.perf_counter() - t0)
            if term or trunc:
                env.reset()
        ts.sort()
        print(f"{ts[len(ts) // 2] * 1e6:.1f}", flush=True)
    env.close()
    conn.close()


def one_core(rounds=7):
    """One env's step p50 with the client and its embedded server where the kernel
    puts them, against both kept to one core (CPU 0), in alternating rounds: two
    child processes of this bench, each with its own server. On 2-vCPU VMs a
    hand-off to the other vCPU waits for it to wake (measured here: p50 615 us
    free, 284 us on one core, 636 us with the server on one core and the client on
    the other)."""
    if not hasattr(os, "sched_setaffinity") or len(os.sched_getaffinity(0)) < 2 or 0 not in os.sched_getaffinity(0):
        print("\n(one-core rows skipped: needs Linux and CPU 0 among at least two cores)")
        return
    import subprocess

    kids = {
        name: subprocess.Popen([sys.executable, __file__, "--latency-child", mode], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
        for name, mode in (("client and server where the kernel puts them", "free"), ("both on CPU 0", "pin"))
    }
    p50 = {name: [] for name in kids}
    try:
        for k in kids.values():
            if k.stdout.readline().strip() != "ready":
                raise RuntimeError("a latency child did not start")
        for _ in range(rounds):
            for name, k in kids.items():
                k.stdin.write("go\n")
                k.stdin.flush()
                p50[name].append(float(k.stdout.readline()))
    finally:
        for k in kids.values():
            k.stdin.close()
            k.wait(timeout=30)
    free, pinned = p50.values()
    rounds_table(
        f"one env's step, embedded server, {rounds} alternating rounds | p50 us, median (min-max)",
        list(p50.items()),
        "where the kernel puts them / one core",
        [f / p for f, p in zip(free, pinned)],
        "{:.0f}",
    )


def main():
    if len(sys.argv) > 2 and sys.argv[1] == "--latency-child":
        latency_child(sys.argv[2] == "pin")
        return
    conn = Connection(sys.argv[1] if len(sys.argv) > 1 else None)
    env = LoaderGymEnv("st14", address=conn.address, episode_time_limit_s=3600.0)
    env.reset(seed=1)
    a = np.array([0.3], dtype=np.float32)

    def single():
        _, _, term, trunc, _ = env.step(a)
        if term or trunc:
            env.reset()

    # Every env alive at once, each stepped for 2 s in turn, in alternating rounds:
    # one host moment does not make one row.
    # The raw config's defaults (every step at the plant's dt), and the 256 envs also
    # at the latest revision (LoaderGym/ST14-Dig-v6: free-air steps).
    vecs = {f"vector env, {n} envs": LoaderGymVectorEnv(n, "st14", address=conn.address) for n in (16, 64, 256)}
    vecs["vector env, 256 envs, revision 5"] = LoaderGymVectorEnv(256, "st14", address=conn.address, revision=5)
    # The R520S's dig task with its v5 ids' plant and its v6 ids' (a 4 ms step).
    vecs["R520S vector env, 256 envs, revision 5"] = LoaderGymVectorEnv(256, "r520s", address=conn.address, revision=5)
    vecs["R520S vector env, 256 envs, revision 6"] = LoaderGymVectorEnv(256, "r520s", address=conn.address, revision=6)
    steppers = [("single env (gymnasium.Env)", 1, single)]
    for name, v in vecs.items():
        v.reset(seed=1)
        acts = np.full((v.num_envs, 1), 0.3, dtype=np.float32)
        steppers.append((name, v.num_envs, lambda v=v, acts=acts: v.step(acts)))
    # SB3's VecEnv: its step is step_async then step_wait, an info dict per env.
    sb3 = SB3VecEnv(256, "st14", address=conn.address)
    sb3.reset()
    acts = np.full((256, 1), 0.3, dtype=np.float32)
    steppers.append(("SB3 VecEnv adapter, 256 envs", 256, lambda: sb3.step(acts)))
    rates = {name: [] for name, _, _ in steppers}
    for _ in range(5):
        for name, n, step in steppers:
            rates[name].append(rate(step, n, 2.0))
    env.close()
    sb3.close()
    for v in vecs.values():
        v.close()
    print(f"host load {os.getloadavg()[0]:.2f}")
    print("| env | envs | env-steps/s, median of 5 alternating rounds of 2 s (min-max) |")
    print("|---|---|---|")
    for name, n, _ in steppers:
        print(f"| {name} | {n} | {spread(rates[name])} |")
    by_version(conn.address)
    for policy in (Policy(1e-3), AcceleratorPolicy(1e-3)):
        ppo_shaped(conn.address, policy, conn.process.pid if conn.process is not None else None)
    print("\n| frame | size | ms per frame, median (min-max) over rounds |")
    print("|---|---|---|")
    for machine, pile, size in (("st14", "reduced", (480, 240)), ("st14", "reduced", (960, 480)), ("r520s", "reduced", (480, 240)), ("st14", "rocks", (480, 240))):
        e = LoaderGymEnv(machine, address=conn.address, pile_model=pile, render_mode="rgb_array", render_size=size)
        obs, info = e.reset(seed=1)
        for _ in range(25):  # into the pile
            obs, _, term, trunc, info = e.step(info["baseline_action"])
            if term or trunc:
                break
        rounds = []
        for _ in range(5):
            t0 = time.perf_counter()
            for _ in range(50):
                e.render()
            rounds.append((time.perf_counter() - t0) / 50 * 1e3)
        rounds.sort()
        print(f"| {machine} {pile} | {size[0]}x{size[1]} | {rounds[2]:.2f} ({rounds[0]:.2f}-{rounds[-1]:.2f}) |")
        e.close()
    connect_costs(conn.address)
    conn.close()
    one_core()


def median_call_ms(call, obs):
    """The median of 9 timings of 20 calls [ms], so a burst of other work does not
    skew a calibration."""
    timings = []
    for _ in range(9):
        t0 = time.perf_counter()
        for _ in range(20):
            call(obs)
        timings.append((time.perf_counter() - t0) / 20)
    return sorted(timings)[4] * 1e3


class Policy:
    """A stand-in forward pass on the CPU: matrix products (numpy releases the GIL in
    them, as torch does), repeated to take about `seconds` per batch whatever its
    size. It competes with the server for this host's cores."""

    name = "inference on the CPU"
    wait_ms = 0.0

    def __init__(self, seconds: float):
        rng = np.random.default_rng(0)
        self.w = rng.standard_normal((256, 256)).astype(np.float32) / 16
        self.x = rng.standard_normal((64, 256)).astype(np.float32)
        self.explore = Exploring()
        self.reps = 1
        self.reps = max(1, round(seconds * 1e3 / median_call_ms(lambda _: self._work(), None)))
        self.call_ms = median_call_ms(self, np.zeros((128, 14), dtype=np.float32))

    def _work(self):
        y = self.x
        for _ in range(self.reps):
            y = np.tanh(y @ self.w)
        return y

    def __call__(self, obs):
        self._work()
        return self.explore(obs)


class AcceleratorPolicy:
    """A stand-in forward pass on an accelerator: the client waits about `seconds`
    per batch with its CPU free (the GIL released, as while a GPU computes), so the
    server has both cores meanwhile."""

    name = "inference on an accelerator (the CPU free while it runs)"

    def __init__(self, seconds: float):
        self.explore = Exploring()
        # time.sleep overshoots by tens of microseconds: aim so the median call lasts `seconds`.
        self.sleep_s = seconds
        over = median_call_ms(self, np.zeros((1, 1), dtype=np.float32)) * 1e-3 - seconds
        self.sleep_s = max(seconds - over, 1e-5)
        self.call_ms = median_call_ms(self, np.zeros((128, 14), dtype=np.float32))
        self.wait_ms = self.call_ms

    def __call__(self, obs):
        time.sleep(self.sleep_s)
        return self.explore(obs)


class Exploring:
    """The stand-in policies' actions: uniform in [-1, 1] for each env, from a seeded
    generator, as a new policy's exploration spreads them. One action for every env
    (0.5, as these loops once sent) keeps the envs' episodes in step: of 128 envs
    over 2,500 steps, 25 % of the episodes ended in steps where 5 or more ended
    (up to 8 at once), against 1 % with these, so every few hundred steps one batch
    held several weighings and resets (a sync step's p99 5.7 ms against its p50
    0.95 ms), which no learner's envs do for long."""

    def __init__(self):
        self.rng = np.random.default_rng(0)

    def __call__(self, obs):
        return self.rng.uniform(-1.0, 1.0, size=(obs.shape[0], 1)).astype(np.float32)


def cpu_s(pid):
    """CPU time a process has used [s] (Linux), or None (no PID, or no /proc)."""
    if pid is None:
        return None
    try:
        with open(f"/proc/{pid}/stat") as f:
            fields = f.read().rsplit(")", 1)[1].split()
        return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")
    except (OSError, ValueError, IndexError):
        return None


def ppo_shaped(address, policy, server_pid=None, batch=128, rounds=7, seconds=1.5, depths=(2, 3)):
    """Env-steps per second of `obs -> policy -> step` over `batch` envs, against
    EnvPool's asynchronous loop over `k * batch` envs with batch_size `batch` for each
    k in `depths` (`recv -> policy -> send`): the same policy call per `batch`
    env-steps, but the server steps the other envs while the policy runs. Alternating
    rounds. With the server's PID (an embedded server), also the CPU each side spends
    per policy call, and the best an overlap of the synchronous loop's costs could
    give on this host's cores: its wall over the larger of the client's serial time
    (its CPU and the policy's wait) and all the CPU spread over every core. An
    asynchronous loop can pass it: it may spend less CPU a call than the synchronous
    one, and part of its client CPU (the recv's answer decoded on the session's reader
    thread) runs while the policy does, off the serial path the bound assumes."""
    sync = LoaderGymVectorEnv(batch, "st14", address=address)
    pools = {k: LoaderGymVectorEnv(k * batch, "st14", address=address, batch_size=batch) for k in depths}
    obs, _ = sync.reset(seed=1)
    for pool in pools.values():
        pool.async_reset(seed=1)

    # Per round of each loop: ms of wall, client CPU and server CPU per policy call.
    costs = {"sync": [], **{k: [] for k in pools}}

    def timed(loop, one):
        t0, c0, s0, k = time.perf_counter(), time.process_time(), cpu_s(server_pid), 0
        while time.perf_counter() - t0 < seconds:
            one()
            k += 1
        wall, s1 = time.perf_counter() - t0, cpu_s(server_pid)
        server = (s1 - s0) / k * 1e3 if s0 is not None and s1 is not None else float("nan")
        costs[loop].append((wall / k * 1e3, (time.process_time() - c0) / k * 1e3, server))
        return k * batch / wall

    def sync_one():
        nonlocal obs
        obs = sync.step(policy(obs))[0]

    def async_one(pool):
        o, _, _, _, info = pool.recv()
        pool.send(policy(o), info["env_id"])

    loops = [("sync", sync_one)] + [(k, lambda pool=pool: async_one(pool)) for k, pool in pools.items()]
    for loop, one in loops:  # warm up
        timed(loop, one)
    for rows in costs.values():
        rows.clear()
    rates = {loop: [] for loop, _ in loops}
    for _ in range(rounds):
        for loop, one in loops:
            rates[loop].append(timed(loop, one))
    med = lambda v: sorted(v)[len(v) // 2]  # noqa: E731
    cores = os.cpu_count()
    print(f"\nPPO-shaped loop, {batch} envs per policy call, {policy.name} ({policy.call_ms:.2f} ms a call), {rounds} alternating rounds of {seconds} s; host load {os.getloadavg()[0]:.2f}")
    print("| loop | env-steps/s, median (min-max) | over synchronous, median of per-round ratios (min-max) |")
    print("|---|---|---|")
    print(f"| synchronous: step {batch} envs, then the policy | {spread(rates['sync'])} | |")
    for k in pools:
        ratio = [a / b for a, b in zip(rates[k], rates["sync"])]
        print(f"| asynchronous: {k * batch} envs, recv/send {batch} (EnvPool) | {spread(rates[k])} | {spread(ratio, '{:.2f}')} |")
    if server_pid is not None:
        print(f"\nCPU per policy call ({batch} env-steps), median over rounds; {cores} cores")
        print("| loop | wall ms | client CPU ms (policy included) | server CPU ms |")
        print("|---|---|---|---|")
        for loop, rows in costs.items():
            name = "sync" if loop == "sync" else f"async, {loop * batch} envs"
            print(f"| {name} | {med([r[0] for r in rows]):.2f} | {med([r[1] for r in rows]):.2f} | {med([r[2] for r in rows]):.2f} |")
        # The client's part is serial (its CPU and the policy's wait, each call); all
        # the CPU shares the cores. No overlap can beat the larger of the two.
        bound = [w / max(c + policy.wait_ms, (c + sv) / cores) for w, c, sv in costs["sync"]]
        print(f"| best an overlap of the synchronous loop's costs could give: sync wall / max(client CPU + policy wait, all CPU / {cores} cores), median (min-max) | {spread(bound, '{:.2f}x')} | | |")
    sync.close()
    for pool in pools.values():
        pool.close()


if __name__ == "__main__":
    main()
