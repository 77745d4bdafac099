"""The `loader-gym` command, as `pip install` puts it on the PATH and as
`python -m loader_gym`: runs the server binary that came with the package
(`loader_gym.connection.find_binary`) with the same arguments, in this process
(exec), so its output, exit code and signals are the binary's own."""

import os
import sys

from .connection import ServerNotFound, find_binary

# Set while this entry point hands over to a binary: if that "binary" is this same
# entry point again (a console script found on the PATH), the loop stops here.
_GUARD = "LOADER_GYM_ENTRY_POINT"


def _is_native(path: str) -> bool:
    """True for an executable file that is not a script (a `#!` text file, such as
    this package's console script)."""
    try:
        with open(path, "rb") as f:
            return f.read(2) != b"#!"
    except OSError:
        return False


def main(argv=None) -> int:
    args = sys.argv[1:] if argv is None else list(argv)
    try:
        binary = find_binary()
    except ServerNotFound as e:
        print(f"loader-gym: {e}", file=sys.stderr)
        return 2
    if os.environ.get(_GUARD) == binary or not _is_native(binary):
        print(
            f"loader-gym: {binary} is a script, not the loader-gym binary; reinstall the package "
            "(`pip install ./clients/python` builds the binary into it) or set LOADER_GYM_BIN",
            file=sys.stderr,
        )
        return 2
    env = dict(os.environ, **{_GUARD: binary})
    os.execve(binary, [binary, *args], env)
    return 0  # not reached: execve replaces this process


if __name__ == "__main__":
    sys.exit(main())
