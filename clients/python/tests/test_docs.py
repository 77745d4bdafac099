"""Every command in the README and the guides under docs/ runs as written: each
```python and ```sh block is run from a scratch folder, with the server built from
this checkout first on the PATH (as `loader-gym`) and as $LOADER_GYM_BIN, and must
exit 0. A block a test cannot run says why in a `<!-- not run: REASON -->` line just
above it; a server that runs until stopped has `<!-- test: until "TEXT" -->` and
passes once it prints TEXT (it is then stopped, and shown to be gone). A fence of
any other kind (```text, a bare ```) is refused, so no command escapes the test."""

from __future__ import annotations

import os
import pathlib
import re
import signal
import subprocess
import sys
import threading
import time

import pytest

REPO = pathlib.Path(__file__).resolve().parents[3]
DOCS = [REPO / "README.md", *sorted((REPO / "docs").glob("*.md"))]
MARKER = re.compile(r"^<!-- (not run: (?P<reason>.+?)|test: until \"(?P<until>[^\"]+)\") -->$")


def blocks(path: pathlib.Path):
    """(line, kind, code, marker) of every fenced block of `path`."""
    lines = path.read_text().splitlines()
    out, i = [], 0
    while i < len(lines):
        if lines[i].startswith("```"):
            kind = lines[i][3:].strip()
            j = i + 1
            while not lines[j].startswith("```"):
                j += 1
            marker = MARKER.match(lines[i - 1]) if i > 0 else None
            out.append((i + 1, kind, "\n".join(lines[i + 1 : j]) + "\n", marker))
            i = j
        i += 1
    return out


ALL = [(p, *b) for p in DOCS for b in blocks(p)]


def test_every_block_is_python_or_shell_and_every_skip_says_why():
    assert len(ALL) >= 10, [p.name for p, *_ in ALL]
    for path, line, kind, code, marker in ALL:
        where = f"{path.relative_to(REPO)}:{line}"
        assert kind in ("python", "sh"), f"{where}: a ```{kind} block; fence commands as ```python or ```sh"
        if marker and marker["reason"]:
            assert len(marker["reason"]) > 10, f"{where}: say why it is not run"
    readme = [b for b in ALL if b[0].name == "README.md"]
    assert sum(1 for *_, m in readme if m and m["reason"]) <= 2, "the README's blocks are run, but for the suite itself and the install it runs"


def env_for_blocks(bin_path: str) -> dict:
    env = dict(os.environ)
    env["PATH"] = f"{pathlib.Path(bin_path).parent}{os.pathsep}{pathlib.Path(sys.executable).parent}{os.pathsep}{env.get('PATH', '')}"
    env["LOADER_GYM_BIN"] = bin_path
    return env


def run_until(cmd, cwd, env, text: str, limit_s: float = 180.0):
    """Runs `cmd` until its output shows `text`; stops it (and its process group);
    whether it showed, and the output."""
    p = subprocess.Popen(["bash", "-c", cmd], cwd=cwd, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, start_new_session=True)
    seen: list[str] = []
    reader = threading.Thread(target=lambda: seen.extend(iter(p.stdout.readline, "")), daemon=True)
    reader.start()
    t0 = time.monotonic()
    try:
        while time.monotonic() - t0 < limit_s and p.poll() is None and not any(text in line for line in seen):
            time.sleep(0.05)
        return any(text in line for line in seen), "".join(seen)
    finally:
        os.killpg(p.pid, signal.SIGTERM)
        p.wait(timeout=30)
        reader.join(timeout=10)


@pytest.mark.parametrize("path,line,kind,code,marker", [b for b in ALL if not (b[4] and b[4]["reason"])], ids=lambda v: v.name if isinstance(v, pathlib.Path) else str(v) if isinstance(v, int) else "")
def test_the_block_runs_as_written(path, line, kind, code, marker, tmp_path):
    bin_path = os.environ.get("LOADER_GYM_BIN") or str(REPO / "target" / "release" / "loader-gym")
    assert os.path.isfile(bin_path), bin_path
    env = env_for_blocks(bin_path)
    where = f"{path.relative_to(REPO)}:{line}"
    if kind == "sh":
        # Commands that name the checkout's own files (cargo, ./scripts) run from its
        # root; their outputs go under target/ or a scratch folder they name.
        cwd = REPO if ("cargo " in code or "./" in code) else tmp_path
        if marker and marker["until"]:
            ok, seen = run_until(code, cwd, env, marker["until"])
            assert ok, f"{where}: never printed {marker['until']!r}:\n{seen[-2000:]}"
            return
        r = subprocess.run(["bash", "-euo", "pipefail", "-c", code], cwd=cwd, env=env, capture_output=True, text=True, timeout=600)
    else:
        r = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, env=env, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, f"{where} exited {r.returncode}:\n{r.stdout[-2000:]}\n{r.stderr[-3000:]}"
