"""Asynchronous steps (EnvPool's send/recv, and SB3's step_async/step_wait) and packed
arrays against a real server: the same trajectories as synchronous steps, envs
returned in the order they finished, misuse refused with a message, the stream
still serving."""

import threading

import numpy as np
import pytest

from loader_gym import LoaderGymError, LoaderGymVectorEnv, SB3VecEnv

SHORT = {"episode_time_limit_s": 2.0}


def session_readers() -> list:
    """The Session reader threads alive now."""
    return [t for t in threading.enumerate() if t.name == "loader-gym-session-reader"]


def recv_and_send_zeros(env, times: int):
    """`times` recvs, each answered with a send of zero actions for its envs."""
    for _ in range(times):
        info = env.recv()[4]
        env.send(np.zeros((len(info["env_id"]), 1), dtype=np.float32), info["env_id"])


def action(env: int, t: int) -> np.ndarray:
    return np.array([np.sin(0.7 * env + 0.13 * t)], dtype=np.float32)


def test_send_and_recv_follow_the_synchronous_trajectories(address):
    n = 6
    sync = LoaderGymVectorEnv(n, "st14", address=address, autoreset="same_step", **SHORT)
    pool = LoaderGymVectorEnv(n, "st14", address=address, autoreset="same_step", batch_size=2, **SHORT)
    assert sync._b.packed and pool._b.asynchronous
    steps = 50
    want = {e: [] for e in range(n)}
    obs, _ = sync.reset(seed=11)
    for e in range(n):
        want[e].append((obs[e].copy(), 0.0, False))
    for t in range(steps):
        obs, rew, term, trunc, info = sync.step(np.stack([action(e, t) for e in range(n)]))
        for e in range(n):
            want[e].append((obs[e].copy(), float(rew[e]), bool(term[e] or trunc[e])))
    assert any(done for e in range(n) for (_, _, done) in want[e]), "no episode ended"

    got = {e: [] for e in range(n)}
    sent = {e: 0 for e in range(n)}
    order = []
    pool.async_reset(seed=11)
    while any(len(g) < steps + 1 for g in got.values()):
        obs, rew, term, trunc, info = pool.recv()
        ids = info["env_id"]
        assert len(ids) == 2 and obs.shape == (2, 14)
        order.append(tuple(ids))
        for j, e in enumerate(ids):
            got[e].append((obs[j].copy(), float(rew[j]), bool(term[j] or trunc[j])))
        live = [e for e in ids if sent[e] < steps]
        if live:
            pool.send(np.stack([action(e, sent[e]) for e in live]), live)
            for e in live:
                sent[e] += 1
    for e in range(n):
        assert len(got[e]) == steps + 1
        for (wo, wr, wd), (go, gr, gd) in zip(want[e], got[e]):
            assert np.array_equal(wo, go) and wr == gr and wd == gd, f"env {e} diverged"
    # async_reset hands out 0-1, 2-3, 4-5; then each pair comes back in the order sent.
    assert order[:3] == [(0, 1), (2, 3), (4, 5)] and order[3:6] == [(0, 1), (2, 3), (4, 5)]
    sync.close()
    pool.close()


def same_infos(a: dict, b: dict):
    """Two vector-env info dicts hold the same keys and values (final infos too)."""
    assert a.keys() == b.keys()
    for k in a:
        if k in ("final_info", "final_obs"):
            for x, y in zip(a[k], b[k]):
                if isinstance(x, dict):
                    assert x.keys() == y.keys() and all(np.array_equal(x[j], y[j]) or x[j] == y[j] for j in x if x[j] is not None), k
                else:
                    assert np.array_equal(x, y), k
        else:
            assert np.array_equal(a[k], b[k], equal_nan=a[k].dtype.kind == "f"), k


def test_packed_infos_equal_plain_ones(address):
    packed = LoaderGymVectorEnv(3, "st14", address=address, autoreset="same_step", **SHORT)
    plain = LoaderGymVectorEnv(3, "st14", address=address, autoreset="same_step", **SHORT)
    plain._b.packed = False
    plain._b.asynchronous = False  # unary steps with repeated fields: the reference

    same_infos(packed.reset(seed=4)[1], plain.reset(seed=4)[1])
    ended = 0
    for t in range(60):
        acts = np.stack([action(e, t) for e in range(3)])
        a, b = packed.step(acts), plain.step(acts)
        same_infos(a[4], b[4])
        ended += int(a[2].any() or a[3].any())
    assert ended, "no episode ended: final infos not compared"
    packed.close()
    plain.close()


def test_misuse_is_refused_and_the_env_goes_on(address):
    env = LoaderGymVectorEnv(3, "st14", address=address, batch_size=1)
    with pytest.raises(RuntimeError, match=r"recv: no envs are sent and not yet received; call async_reset\(\) or send\(\) first"):
        env.recv()
    env.async_reset(seed=1)
    with pytest.raises(ValueError, match=r"batch_size = 4: allowed a whole number from 1 to num_envs \(3\)"):
        LoaderGymVectorEnv(3, "st14", address=address, batch_size=4)
    for _ in range(3):
        env.recv()
    env.send(np.zeros((1, 1)), [2])
    with pytest.raises(ValueError, match="env 2 is sent and not yet received"):
        env.send(np.zeros((1, 1)), [2])
    with pytest.raises(ValueError, match=r"env_id = 3: allowed 0 to 2"):
        env.send(np.zeros((1, 1)), [3])
    with pytest.raises(ValueError, match=r"actions: expected 2 envs x 1 components"):
        env.send(np.zeros((3, 1)), [0, 1])
    with pytest.raises(RuntimeError, match="1 envs are sent and not yet received"):
        env.step(np.zeros((3, 1)))
    # Out-of-range actions fail at their recv, naming the env; the env goes on.
    env.send(np.full((1, 1), 5.0), [0])
    assert list(env.recv()[4]["env_id"]) == [2]
    with pytest.raises(LoaderGymError, match=r"actions\[0\] \(env 0, bucket_valve\) = 5") as failed:
        env.recv()
    assert failed.value.failed_send_env_ids == (0,)
    assert env._b.in_flight == 0 and env._b.session is not None  # the stream goes on
    obs, rew, term, trunc, info = env.step(np.zeros((3, 1)))
    assert obs.shape == (3, 14) and obs.flags.writeable
    env.close()


def test_sb3_step_async_and_step_wait_send_and_receive_and_match_step(address):
    a = SB3VecEnv(3, "st14", address=address, **SHORT)
    b = SB3VecEnv(3, "st14", address=address, **SHORT)
    assert np.array_equal(a.reset(), b.reset())
    for t in range(60):
        acts = np.stack([action(e, t) for e in range(3)])
        a.step_async(acts)
        # Sent (it travels with step_wait's recv, one message).
        assert a._b.in_flight == 3
        b._b.asynchronous = False  # b steps synchronously: the reference
        b.step_async(acts)
        ob, rb, db, ib = b.step_wait()
        oa, ra, da, ia = a.step_wait()
        assert np.array_equal(oa, ob) and np.array_equal(ra, rb) and np.array_equal(da, db)
        for x, y in zip(ia, ib):
            if "terminal_observation" in y:
                assert np.array_equal(x["terminal_observation"], y["terminal_observation"])
    a.close()
    b.close()


def test_a_recv_goes_ahead_while_the_caller_computes_and_its_reader_ends_with_the_env(address):
    before = len(session_readers())
    env = LoaderGymVectorEnv(6, "st14", address=address, batch_size=2)
    env.async_reset(seed=5)
    recv_and_send_zeros(env, 3)  # the reset's observations, no server call
    # The first send opened the stream, and with it its reader.
    assert not env._b._ahead and len(session_readers()) == before + 1
    obs, _, _, _, info = env.recv()
    # 4 envs still in flight: the next recv of 2 is on the stream already.
    assert list(env._b._ahead) == [2] and len(session_readers()) == before + 1
    assert list(info["env_id"]) == [0, 1]
    # The send goes at once and carries the recv after next (one message).
    env.send(np.zeros((2, 1), dtype=np.float32), info["env_id"])
    assert list(env._b._ahead) == [2, 2] and env._b._unsent is None
    with pytest.raises(RuntimeError, match="6 envs are sent and not yet received"):
        env.step(np.zeros((6, 1)))
    assert list(env.recv()[4]["env_id"]) == [2, 3]
    # Drained without sends: the answers put ahead, then one put when 2 were left.
    assert list(env.recv()[4]["env_id"]) == [4, 5] and list(env.recv()[4]["env_id"]) == [0, 1]
    assert env._b.in_flight == 0 and not env._b._ahead
    env.step(np.zeros((6, 1)))  # synchronous steps again
    env.close()
    for t in session_readers()[before:]:
        t.join(timeout=5)
    assert len(session_readers()) == before, "the reader thread ended with its stream"


def test_env_ids_must_be_whole_numbers_in_range_each_once(address):
    env = LoaderGymVectorEnv(3, "st14", address=address, batch_size=1)
    env.reset(seed=1)
    for ids, message in (
        ([1.5], r"env_id = \[1.5\]: allowed whole numbers 0 to 2"),
        ([True], r"env_id = \[True\]: allowed whole numbers 0 to 2"),
        ([3], r"env_id = 3: allowed 0 to 2"),
        ([-1], r"env_id = -1: allowed 0 to 2"),
        ([1, 1], r"env_id: \[1, 1\] repeats an env"),
        ([], r"env_id: no envs; allowed one or more"),
    ):
        with pytest.raises(ValueError, match=message):
            env.send(np.zeros((len(ids), 1)), ids)
    env.send(np.zeros((1, 1)), [2.0])  # a whole number as a float is env 2
    assert list(env.recv()[4]["env_id"]) == [2]
    env.close()


def test_a_failed_send_behind_recvs_put_ahead_is_reported_once_and_the_rest_come_back(address):
    env = LoaderGymVectorEnv(6, "st14", address=address, batch_size=2)
    env.async_reset(seed=5)
    zeros = np.zeros((2, 1), dtype=np.float32)
    for _ in range(7):
        env.send(zeros, env.recv()[4]["env_id"])
    assert len(env._b._ahead) == 2
    bad = [int(i) for i in env.recv()[4]["env_id"]]
    env.send(np.full((2, 1), 5.0, dtype=np.float32), bad)  # out of range: fails as it steps
    seen, errors = [], []
    while env._b.in_flight:
        try:
            seen += [int(i) for i in env.recv()[4]["env_id"]]
        except LoaderGymError as e:
            errors.append(e)
    assert len(errors) == 1 and sorted(errors[0].failed_send_env_ids) == sorted(bad), errors
    assert "bucket_valve" in errors[0].message
    assert sorted(seen) == sorted(set(range(6)) - set(bad))
    assert env._b.session is not None and not env._b._ahead  # the stream goes on
    obs = env.step(np.zeros((6, 1)))[0]
    assert obs.shape == (6, 14)
    env.close()


def test_a_recv_put_ahead_that_a_failed_send_left_short_is_dropped_not_the_stream(address):
    """A send of 4 envs (two recvs' worth) fails while recvs of 2 are put ahead; one
    of them, put when the 4 still counted as in flight, now asks for more envs than
    stay, and the server refuses it. The user sees the send's error once, the next
    answer stands in, every good env comes back and the stream goes on."""
    env = LoaderGymVectorEnv(6, "st14", address=address, batch_size=2)
    env.async_reset(seed=5)
    for _ in range(6):
        env.send(np.zeros((2, 1), dtype=np.float32), env.recv()[4]["env_id"])
    held = [int(i) for i in env.recv()[4]["env_id"]] + [int(i) for i in env.recv()[4]["env_id"]]
    env.send(np.full((4, 1), 5.0, dtype=np.float32), held)  # out of range: fails as it steps
    errors, back, one_by_one = [], [], []
    while env._b.in_flight or one_by_one:
        if one_by_one:  # sends of one env each: too few to fill a recv of 2 alone
            env.send(np.zeros((1, 1), dtype=np.float32), [one_by_one.pop()])
        try:
            ids = [int(i) for i in env.recv()[4]["env_id"]]
        except LoaderGymError as e:
            errors.append(e)
            continue
        back += ids
        if len(back) <= 4:
            one_by_one += ids
    assert len(errors) == 1 and sorted(errors[0].failed_send_env_ids) == sorted(held), errors
    assert set(back) == set(range(6)) - set(held)
    assert env._b.session is not None and not env._b._ahead
    env.step(np.zeros((6, 1)))
    env.close()


def test_a_failed_send_behind_a_partly_received_one_frees_its_own_envs(address):
    env = LoaderGymVectorEnv(6, "st14", address=address, batch_size=3)
    env.reset(seed=2)
    env.send(np.zeros((4, 1), dtype=np.float32), [0, 1, 2, 3])
    assert list(env.recv()[4]["env_id"]) == [0, 1, 2]  # env 3 stepped, not yet received
    env.send(np.full((2, 1), 5.0, dtype=np.float32), [4, 5])
    with pytest.raises(LoaderGymError) as failed:
        env.recv()
    assert failed.value.failed_send_env_ids == (4, 5)
    # The client forgets the failed send, not the older one it still waits on.
    assert list(env.recv()[4]["env_id"]) == [3]
    assert env._b.in_flight == 0 and not env._b._sends
    env.step(np.zeros((6, 1)))
    env.close()


def test_random_sequences_of_recvs_and_sends_with_failures_stay_in_step(address):
    """Seeded random EnvPool-style sequences: recvs, sends of random subsets of the
    envs held, one send in five out of range. Each failed send is raised once, by
    name; every other env comes back; the stream and the envs go on."""
    import random

    rng = random.Random(1)
    for trial in range(60):
        n = rng.choice([3, 4, 6, 8])
        batch = rng.choice([b for b in (1, 2, 3) if b <= n // 2])
        env = LoaderGymVectorEnv(n, "st14", address=address, batch_size=batch)
        env.async_reset(seed=trial)
        held, errors, bad = [], 0, 0

        def recv():
            nonlocal errors
            try:
                return [int(i) for i in env.recv()[4]["env_id"]]
            except LoaderGymError as e:
                assert e.failed_send_env_ids and "bucket_valve" in e.message, (trial, e)
                errors += 1
                return []

        for _ in range(30):
            if (env._b.in_flight or env._reset_left is not None) and (not held or rng.random() < 0.6):
                held += recv()
            elif held:
                k = rng.randint(1, len(held))
                part, held = held[:k], held[k:]
                wrong = rng.random() < 0.2
                bad += wrong
                env.send(np.full((k, 1), 5.0 if wrong else 0.0, dtype=np.float32), part)
        while env._b.in_flight:
            recv()
        assert errors == bad and not env._b._ahead and env._b.session is not None, (trial, n, batch, errors, bad)
        env.step(np.zeros((n, 1), dtype=np.float32))
        env.close()


def test_recvs_decoded_on_the_reader_thread_equal_those_the_caller_decodes(address):
    on = []
    pools, caller_decodes = [], [0, 0]
    for k in range(2):
        p = LoaderGymVectorEnv(6, "st14", address=address, autoreset="same_step", batch_size=2, **SHORT)
        if k == 0:
            d = p._b.decode
            p._b.decode = lambda r, d=d: (on.append(threading.current_thread().name), d(r))[1]
        else:
            p._b.decode = None  # every answer decoded by the caller: the reference
        result = p._result
        p._result = lambda r, n, k=k, result=result: (caller_decodes.__setitem__(k, caller_decodes[k] + 1), result(r, n))[1]
        p.async_reset(seed=7)
        pools.append(p)
    ended = 0
    for t in range(90):
        a, b = pools[0].recv(), pools[1].recv()
        for x, y in zip(a[:4], b[:4]):
            assert np.array_equal(x, y), f"recv {t}"
        same_infos(a[4], b[4])
        ended += int("final_info" in a[4])
        ids = a[4]["env_id"]
        acts = np.stack([action(int(e), t) for e in ids])
        pools[0].send(acts, ids)
        pools[1].send(acts, ids)
    assert ended, "no episode ended: final infos not compared"
    # The first three recvs are the reset's observations, read without the server.
    assert caller_decodes == [0, 87], "every answer of the first env was decoded on its reader thread"
    assert len(on) >= 87 and set(on) == {"loader-gym-session-reader"}
    for p in pools:
        p.close()


def test_a_dropped_env_in_the_middle_of_asynchronous_steps_ends_its_reader_thread(address):
    import gc

    before = set(session_readers())
    env = LoaderGymVectorEnv(4, "st14", address=address, batch_size=2)
    env.async_reset(seed=3)
    recv_and_send_zeros(env, 6)
    # This env's reader, whatever other tests' readers do meanwhile.
    (mine,) = set(session_readers()) - before
    assert env._b.in_flight == 4 and env._b._ahead
    # Nothing the reader thread holds (its decoder included) keeps the env alive.
    del env
    gc.collect()
    mine.join(timeout=10)
    assert not mine.is_alive(), "the dropped env's reader thread still runs"
