"""DeepMind's own dm_env_rpc compliance suite (dm-env-rpc from PyPI), all five
classes, against loader-gym's dm_env_rpc.v1.Environment service on the real server,
and dm_env's EnvironmentTestMixin through the upstream DmEnvAdaptor."""

import grpc
import numpy as np
import pytest
from absl.testing import absltest
from dm_env import test_utils
from dm_env_rpc.v1 import compliance
from dm_env_rpc.v1 import connection as dm_connection
from dm_env_rpc.v1 import dm_env_adaptor, dm_env_rpc_pb2, error, tensor_utils

import loader_gym

_SERVER = None


def server_address():
    """One embedded loader-gym server for this module's tests (stopped at exit)."""
    global _SERVER
    if _SERVER is None:
        _SERVER = loader_gym.Connection()
    return _SERVER.address


def setup_module():
    server_address()


def teardown_module():
    global _SERVER
    if _SERVER is not None:
        _SERVER.close()
        _SERVER = None


class Link:
    """A dm_env_rpc connection (one Process stream) to the server."""

    def __init__(self):
        self.channel = grpc.insecure_channel(server_address())
        grpc.channel_ready_future(self.channel).result(timeout=10)
        self.connection = dm_connection.Connection(self.channel)

    def close(self):
        self.connection.close()
        self.channel.close()


class Joined(Link):
    """A connection joined to a fresh default world."""

    def __init__(self, settings=None):
        super().__init__()
        self.world_name = self.connection.send(dm_env_rpc_pb2.CreateWorldRequest(settings=settings or {})).world_name
        self.specs = self.connection.send(dm_env_rpc_pb2.JoinWorldRequest(world_name=self.world_name)).specs

    def close(self):
        try:
            self.connection.send(dm_env_rpc_pb2.LeaveWorldRequest())
            self.connection.send(dm_env_rpc_pb2.DestroyWorldRequest(world_name=self.world_name))
        finally:
            super().close()


class LoaderGymCreateDestroyWorld(compliance.CreateDestroyWorld):
    @property
    def connection(self):
        return self._link.connection

    @property
    def required_world_settings(self):
        return {}

    @property
    def invalid_world_settings(self):
        return {
            "invalid_setting": tensor_utils.pack_tensor(123),
            "machine": tensor_utils.pack_tensor("cat950"),
            "control_period_s": tensor_utils.pack_tensor("fast"),
            "nominal": tensor_utils.pack_tensor(np.array([True, False])),
        }

    @property
    def has_multiple_world_support(self):
        return True

    def setUp(self):
        self._link = Link()
        super().setUp()

    def tearDown(self):
        super().tearDown()
        self._link.close()


class OwnWorld:
    """A suite class's own connection and world: created in setUp; after the
    suite's own tearDown, left (a no-op when not joined), destroyed and closed."""

    @property
    def connection(self):
        return self._link.connection

    @property
    def world_name(self):
        return self._world_name

    def setUp(self):
        self._link = Link()
        self._world_name = self.connection.send(dm_env_rpc_pb2.CreateWorldRequest()).world_name
        super().setUp()

    def tearDown(self):
        super().tearDown()
        try:
            self.connection.send(dm_env_rpc_pb2.LeaveWorldRequest())
            self.connection.send(dm_env_rpc_pb2.DestroyWorldRequest(world_name=self._world_name))
        finally:
            self._link.close()


class LoaderGymJoinLeaveWorld(OwnWorld, compliance.JoinLeaveWorld):
    @property
    def invalid_join_settings(self):
        return {"invalid_setting": tensor_utils.pack_tensor(123), "seed": tensor_utils.pack_tensor(-4)}


class LoaderGymReset(OwnWorld, compliance.Reset):
    def join_world(self):
        return self.connection.send(dm_env_rpc_pb2.JoinWorldRequest(world_name=self._world_name)).specs


class LoaderGymResetWorld(OwnWorld, compliance.ResetWorld):
    pass


class LoaderGymStep(compliance.Step):
    @property
    def connection(self):
        return self._link.connection

    @property
    def specs(self):
        return self._link.specs

    def setUp(self):
        super().setUp()
        self._link = Joined()

    def tearDown(self):
        self._link.close()
        super().tearDown()


class LoaderGymFullTaskStep(LoaderGymStep):
    """The same suite on the full task: five action components, a discrete gear."""

    def setUp(self):
        absltest.TestCase.setUp(self)
        self._link = Joined({"task": tensor_utils.pack_tensor("full"), "machine": tensor_utils.pack_tensor("r520s")})


class LoaderGymDmEnv(test_utils.EnvironmentTestMixin, absltest.TestCase):
    """dm_env's own checks through the upstream adaptor."""

    def make_object_under_test(self):
        self._link = Link()
        env, self._world = dm_env_adaptor.create_and_join_world(self._link.connection, create_world_settings={}, join_world_settings={})
        return env

    def make_action_sequence(self):
        # Curl for a while: the dig runs on to its end.
        for _ in range(400):
            yield {"bucket_valve": np.float32(0.6)}

    def tearDown(self):
        super().tearDown()
        self._link.close()


def test_a_dig_through_dm_env_ends_with_its_payload_and_the_alcs_command_observed():
    link = Link()
    env, world = dm_env_adaptor.create_and_join_world(link.connection, create_world_settings={"machine": tensor_utils.pack_tensor("r520s")}, join_world_settings={"seed": tensor_utils.pack_tensor(np.int64(7))})
    t = env.reset()
    assert t.first() and set(t.observation) >= {"boom_force", "baseline_action"}
    assert t.reward is None and t.discount is None
    steps, total = 0, 0.0
    while not t.last():
        # Play the ALC's own command: the dig finishes.
        t = env.step({"bucket_valve": np.float32(t.observation["baseline_action"][0])})
        steps += 1
        total += float(t.reward)
    # The latest revision pays the payload as it is captured: the return is the
    # weighed tonnes, less the time cost.
    assert t.discount == 0.0 and total > 0.3, (total, t.discount)
    assert 10 < steps < 2000
    env.close()
    link.close()


def test_errors_name_the_uid_and_the_range():
    link = Joined()
    c = link.connection
    c.send(dm_env_rpc_pb2.StepRequest())  # the first step starts the episode
    with pytest.raises(error.DmEnvRpcError, match=r"actions\[uid 1\] \(bucket_valve\) = 2: allowed \[-1, 1\]"):
        c.send(dm_env_rpc_pb2.StepRequest(actions={1: tensor_utils.pack_tensor(np.float32(2.0))}))
    with pytest.raises(error.DmEnvRpcError, match="uid 99 is not an observation"):
        c.send(dm_env_rpc_pb2.StepRequest(requested_observations=[99]))
    with pytest.raises(error.DmEnvRpcError, match=r"colour.*: not a world setting; allowed machine, pile"):
        c.send(dm_env_rpc_pb2.CreateWorldRequest(settings={"colour": tensor_utils.pack_tensor("yellow")}))
    link.close()
