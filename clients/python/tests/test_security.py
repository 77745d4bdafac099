"""TLS and bearer tokens against a real `loader-gym serve` started for this test."""

import shutil
import subprocess

import numpy as np
import pytest

from loader_gym import Connection, LoaderGymEnv, LoaderGymError
from loader_gym.connection import find_binary

TOKEN = "py-test-token-0123456789"


@pytest.fixture
def tls_server(tmp_path):
    openssl = shutil.which("openssl")
    assert openssl, "openssl is needed to make the test certificate"
    cert, key = tmp_path / "cert.pem", tmp_path / "key.pem"
    subprocess.run(
        [openssl, "req", "-x509", "-newkey", "ec", "-pkeyopt", "ec_paramgen_curve:prime256v1", "-nodes", "-days", "1",
         "-subj", "/CN=localhost", "-addext", "subjectAltName=DNS:localhost,IP:127.0.0.1",
         "-keyout", str(key), "-out", str(cert)],
        check=True, capture_output=True,
    )
    tokens = tmp_path / "tokens"
    tokens.write_text(f"# test\nalice {TOKEN}\n")
    proc = subprocess.Popen(
        [find_binary(), "serve", "--listen", "127.0.0.1:0", "--token-file", str(tokens), "--tls-cert", str(cert), "--tls-key", str(key)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )
    line = proc.stdout.readline()
    assert line.startswith("listening on "), (line, proc.stderr.read() if proc.poll() is not None else "")
    yield line.split()[-1], str(cert)
    proc.terminate()
    assert proc.wait(timeout=15) == 0
    assert proc.poll() is not None


def test_a_tls_client_with_the_token_is_served(tls_server):
    address, cert = tls_server
    conn = Connection(address, token=TOKEN, tls_roots=cert)
    assert conn.info.principal == "alice" and conn.info.requires_token
    conn.close()
    env = LoaderGymEnv("st14", address=address, token=TOKEN, tls_roots=cert)
    obs, _ = env.reset(seed=1)
    obs2, reward, *_ = env.step(np.array([0.5], dtype=np.float32))
    assert obs.shape == obs2.shape and np.isfinite(reward)
    env.close()


def test_without_the_token_the_server_refuses(tls_server, monkeypatch):
    address, cert = tls_server
    monkeypatch.delenv("LOADER_GYM_TOKEN", raising=False)
    with pytest.raises(LoaderGymError) as e:
        Connection(address, tls_roots=cert)
    assert e.value.code.name == "UNAUTHENTICATED"
    with pytest.raises(LoaderGymError):
        Connection(address, token="wrong-token-0123456789", tls_roots=cert)
    # The token from the environment works too.
    monkeypatch.setenv("LOADER_GYM_TOKEN", TOKEN)
    Connection(address, tls_roots=cert).close()
