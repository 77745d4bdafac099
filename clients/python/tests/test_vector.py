"""Vector env and SB3 adapter autoreset semantics at an episode boundary."""

import numpy as np
from gymnasium.vector import AutoresetMode

from loader_gym import LoaderGymVectorEnv, SB3VecEnv

SHORT = {"episode_time_limit_s": 9.0, "observation_scaling": "raw"}


def run_to_end(step, n_envs):
    for _ in range(400):
        out = step()
        term, trunc = out[2], out[3]
        if np.any(term | trunc):
            return out
    raise AssertionError("no episode ended")


def test_next_step_autoreset_resets_on_the_following_step(address):
    env = LoaderGymVectorEnv(2, "st14", address=address, autoreset="next_step", **SHORT)
    assert env.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    obs, info = env.reset(seed=3)
    assert obs.shape == (2, 14)
    actions = np.zeros((2, 1), dtype=np.float32)
    obs, rew, term, trunc, info = run_to_end(lambda: env.step(actions), 2)
    ended = np.flatnonzero(term | trunc)
    assert (info["episode_index"][ended] == 0).all()
    obs2, rew2, term2, trunc2, info2 = env.step(actions)
    assert (info2["episode_index"][ended] == 1).all(), "the step after the end resets"
    assert (rew2[ended] == 0).all() and not (term2[ended] | trunc2[ended]).any()
    env.close()


def test_same_step_autoreset_reports_final_observations(address):
    env = LoaderGymVectorEnv(2, "st14", address=address, autoreset="same_step", **SHORT)
    env.reset(seed=3)
    actions = np.zeros((2, 1), dtype=np.float32)
    obs, rew, term, trunc, info = run_to_end(lambda: env.step(actions), 2)
    ended = np.flatnonzero(term | trunc)
    for i in ended:
        assert info["_final_obs"][i]
        assert info["final_info"][i]["episode_index"] == 0 and info["episode_index"][i] == 1
        assert info["final_obs"][i][0] >= 9.0 > obs[i][0], "final obs at the limit; returned obs is the reset one"
    env.close()


def test_sb3_adapter_terminal_observation_is_the_true_last_observation(address):
    sb3 = SB3VecEnv(2, "st14", address=address, seed=3, **SHORT)
    ref = LoaderGymVectorEnv(2, "st14", address=address, autoreset="next_step", **SHORT)
    sb3.reset()
    ref.reset(seed=3)
    actions = np.zeros((2, 1), dtype=np.float32)
    for _ in range(400):
        sb3.step_async(actions)
        obs, rew, done, infos = sb3.step_wait()
        r_obs, r_rew, r_term, r_trunc, _ = ref.step(actions)
        if done.any():
            i = int(np.flatnonzero(done)[0])
            np.testing.assert_array_equal(infos[i]["terminal_observation"], r_obs[i])
            assert infos[i]["TimeLimit.truncated"] == bool(r_trunc[i] and not r_term[i])
            assert infos[i]["episode"]["l"] > 0, "Monitor-style episode statistics for SB3"
            assert not np.array_equal(obs[i], r_obs[i]), "SB3 gets the reset observation in the same step"
            break
        np.testing.assert_array_equal(obs, r_obs)
    else:
        raise AssertionError("no episode ended")
    sb3.close()
    ref.close()


def test_batch_infos_are_each_envs_info_exactly(address):
    """`info_dicts`, the SB3 adapter's and the final infos' column-wise path, gives
    each env's `info_dict`: the same keys in the same order, values of the same type,
    NaN as None; from packed and from plain responses, over steps that end episodes
    and digs that reach breakout, and for a subset of envs."""
    from loader_gym.session import step_arrays
    from loader_gym.spaces import info_columns, info_dict, info_dicts

    def same(fast, ref):
        assert len(fast) == len(ref)
        for a, b in zip(fast, ref):
            assert list(a) == list(b)
            for k in b:
                if k == "baseline_action":
                    assert a[k].dtype == b[k].dtype and np.array_equal(a[k], b[k])
                else:
                    assert type(a[k]) is type(b[k]) and a[k] == b[k], k

    envs = {p: LoaderGymVectorEnv(3, "st14", address=address, autoreset="same_step") for p in (True, False)}
    envs[False]._b.packed = envs[False]._b.asynchronous = False  # plain repeated fields
    seen = {"none": 0, "value": 0, "final": 0}
    for packed, env in envs.items():
        b = env._b
        r = b.reset(seed=2)
        cols, _ = info_columns(r, 3)
        same(info_dicts(r.info, 3, b.act_len, cols), [info_dict(r.info, i, b.act_len, cols) for i in range(3)])
        acts = env._result(b.step(np.zeros((3, 1), dtype=np.float32)), 3)[4]["baseline_action"]
        for _ in range(3000):
            r = b.step(acts)
            assert r.HasField("packed") == packed
            cols, final_cols = info_columns(r, 3)
            infos = info_dicts(r.info, 3, b.act_len, cols)
            same(infos, [info_dict(r.info, i, b.act_len, cols) for i in range(3)])
            same(info_dicts(r.info, 3, b.act_len, cols, [2, 0]), [infos[2], infos[0]])
            seen["none"] += sum(d["dig_time_s"] is None for d in infos)
            ended = [int(i) for i in np.flatnonzero(step_arrays(r, 3, b.obs_len)[4])]
            if ended:
                finals = info_dicts(r.final_info, 3, b.act_len, final_cols, ended)
                same(finals, [info_dict(r.final_info, i, b.act_len, final_cols) for i in ended])
                seen["final"] += len(ended)
                seen["value"] += sum(d["dig_time_s"] is not None for d in finals)
            acts = env._result(r, 3)[4]["baseline_action"]
            if seen["final"] >= 3 * (1 + (not packed)) and seen["value"]:
                break
        env.close()
    assert seen["none"] and seen["value"] and seen["final"] >= 6, seen


def test_phases_outside_the_enum_read_unknown():
    from loadergym.v3 import loadergym_pb2 as pb

    from loader_gym.spaces import info_arrays

    assert list(info_arrays(pb.BatchInfo(phase=[2, 99, -3, 5]), 4, 1)["phase"]) == ["dig", "unknown", "unknown", "failed"]
