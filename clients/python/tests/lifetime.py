"""Finding embedded servers by a tag in their environment (inherited from whatever
started them), and waiting for them to be gone; for the orphan tests."""

from __future__ import annotations

import os
import pathlib
import time


def tagged_servers(tag: str) -> list[int]:
    """PIDs of live (not zombie) `loader-gym` processes whose environment carries
    LOADER_GYM_TEST_TAG=tag."""
    needle = f"LOADER_GYM_TEST_TAG={tag}".encode()
    out = []
    for proc in pathlib.Path("/proc").iterdir():
        if not proc.name.isdigit():
            continue
        try:
            if b"loader-gym" not in (proc / "cmdline").read_bytes().split(b"\0")[0]:
                continue
            if needle not in (proc / "environ").read_bytes().split(b"\0"):
                continue
            state = (proc / "stat").read_text().rsplit(")", 1)[1].split()[0]
        except (FileNotFoundError, ProcessLookupError, PermissionError):
            continue
        if state != "Z":
            out.append(int(proc.name))
    return out


def alive(pid: int) -> bool:
    try:
        state = pathlib.Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (FileNotFoundError, ProcessLookupError):
        return False
    return state != "Z"


def wait_gone(tag: str, pids=(), timeout_s: float = 10.0) -> list[int]:
    """Waits until no tagged server is left and none of `pids` is alive (an exiting
    process's environment may already be unreadable, so a PID is checked by itself);
    returns those still alive at the deadline."""
    deadline = time.monotonic() + timeout_s
    while True:
        left = sorted(set(tagged_servers(tag)) | {p for p in pids if alive(p)})
        if not left or time.monotonic() > deadline:
            return left
        time.sleep(0.1)


def tagged_env(tag: str) -> dict:
    env = dict(os.environ)
    env["LOADER_GYM_TEST_TAG"] = tag
    return env
