"""Starting and stopping a graph of node processes (what ros2 launch would do here).

Each node runs as its own process, started from its installed executable
(`<prefix>/lib/<package>/<executable>`, resolved through the ament index as
`ros2 run` does), in its own session so that the graph is shut down in a
chosen order: the simulator first, the controllers next and the recorder last,
so that the bag holds everything that was published.
"""

from __future__ import annotations

import os
import re
import signal
import subprocess
import time
from collections.abc import Mapping, Sequence
from pathlib import Path


class LaunchError(RuntimeError):
    """A node could not be found or started."""


#: The robot's log line when it is stopped mid-run (SIGINT, SIGTERM), with its sim time:
#: a launcher names the time of a controller's death from the robot's own clock, which no
#: starved listener can make early (format with t [s]).
STOPPED_AT = "stopped at sim time {t:.6f} s"
_STOPPED_AT = re.compile(r"stopped at sim time (\d+\.\d+) s")


def stopped_sim_time(log_text: str) -> float | None:
    """The sim time [s] of the last STOPPED_AT line in a robot's log text, None if none."""
    found = _STOPPED_AT.findall(log_text)
    return float(found[-1]) if found else None


def executable_paths(package: str) -> list[str]:
    """All executable files under <prefix>/lib/<package> (sorted, dot-folders skipped).

    The prefix comes from the ament index, as ros2run resolves it. Raises
    LaunchError "Package '<package>' not found" when the index does not know it.
    """
    from ament_index_python.packages import PackageNotFoundError, get_package_prefix

    try:
        prefix = get_package_prefix(package)
    except (PackageNotFoundError, ValueError):
        raise LaunchError(f"Package '{package}' not found") from None
    base = os.path.join(prefix, "lib", package)
    found = []
    for dirpath, dirnames, filenames in os.walk(base):
        dirnames[:] = sorted(d for d in dirnames if not d.startswith("."))
        for filename in sorted(filenames):
            path = os.path.join(dirpath, filename)
            if os.access(path, os.X_OK):
                found.append(path)
    return found


def find_executable(package: str, executable: str) -> Path:
    """The one executable of package named executable, resolved as `ros2 run` does.

    Raises LaunchError naming the package or executable that is missing, or the
    several that match.
    """
    paths = executable_paths(package)
    matches = [p for p in paths if os.path.basename(p) == executable]
    if not matches:
        names = ", ".join(sorted({os.path.basename(p) for p in paths})) or "none"
        raise LaunchError(
            f"No executable found: {executable!r} in package '{package}' (executables: {names})"
        )
    if len(matches) > 1:
        raise LaunchError(f"Multiple executables found: {', '.join(matches)}")
    return Path(matches[0])


def ros_args(params: Mapping[str, object] | None = None, remaps: Sequence[str] = ()) -> list[str]:
    """`--ros-args -p name:=value ... -r from:=to ...` for a node's command line."""
    out: list[str] = []
    for k, v in (params or {}).items():
        if isinstance(v, bool):
            text = "true" if v else "false"
        elif isinstance(v, (list, tuple)):
            text = "[" + ",".join(f"'{x}'" if isinstance(x, str) else str(x) for x in v) + "]"
        else:
            text = str(v)
        out += ["-p", f"{k}:={text}"]
    for r in remaps:
        out += ["-r", r]
    return ["--ros-args", *out] if out else []


class NodeProcess:
    """One node process with its output in a log file.

    name: a label for messages; argv: the command; log_path: where stdout and
    stderr go (the log is kept next to the bag).
    """

    def __init__(
        self,
        name: str,
        argv: Sequence[str],
        log_path: Path,
        env: Mapping[str, str] | None = None,
    ):
        self.name = name
        self.argv = [str(a) for a in argv]
        self.log_path = Path(log_path)
        self.log_path.parent.mkdir(parents=True, exist_ok=True)
        self._log = open(self.log_path, "ab")  # noqa: SIM115 - lives as long as the process
        try:
            self.proc = subprocess.Popen(
                self.argv,
                stdout=self._log,
                stderr=subprocess.STDOUT,
                stdin=subprocess.DEVNULL,
                env=dict(os.environ if env is None else env),
                start_new_session=True,
            )
        except OSError as exc:
            self._log.close()
            raise LaunchError(f"cannot start {name}: {exc}") from None

    @property
    def returncode(self) -> int | None:
        """Exit status, or None while running."""
        return self.proc.poll()

    def wait(self, timeout: float | None = None) -> int | None:
        """Wait for exit up to timeout [s]; the exit status or None."""
        try:
            return self.proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            return None

    def send(self, sig: int) -> bool:
        """Send sig to the process group; False if the process has already exited."""
        if self.proc.poll() is not None:
            return False
        try:
            os.killpg(self.proc.pid, sig)
        except ProcessLookupError:
            return False
        return True

    def stop(
        self,
        grace_s: float = 5.0,
        signals: Sequence[int] = (signal.SIGINT, signal.SIGTERM, signal.SIGKILL),
    ) -> int:
        """Each of signals in turn to the process group, grace_s [s] apart; the exit status.

        The group, not the process: wrapper scripts and their children stop too.
        """
        for sig in signals:
            if self.proc.poll() is not None:
                break
            try:
                os.killpg(self.proc.pid, sig)
            except ProcessLookupError:
                break
            if self.wait(grace_s) is not None:
                break
        status = self.proc.wait()
        self._log.close()
        return status

    def tail(self, lines: int = 15) -> str:
        """The last lines of the node's log (for error messages)."""
        try:
            text = self.log_path.read_text(errors="replace").splitlines()
        except OSError:
            return ""
        return "\n".join(text[-lines:])


def describe_exit(status: int) -> str:
    """A process exit status in words: "SIGKILL" for a signal (status < 0, as Popen gives
    it; 128 + n from a shell), else "exit status N"."""
    n = -status if status < 0 else status - 128 if 128 < status < 128 + 65 else 0
    if n:
        try:
            return signal.Signals(n).name
        except ValueError:
            return f"signal {n}"
    return f"exit status {status}"


def first_exited(
    procs: Mapping[str, NodeProcess], skip: Sequence[str] = ()
) -> tuple[str, int] | None:
    """(name, exit status) of the first of procs (in their order) that has exited, skipping
    the names in skip; None while all run. A poll, no wait: for a launcher's watchdog."""
    for name, p in procs.items():
        if name in skip:
            continue
        status = p.returncode
        if status is not None:
            return name, status
    return None


def wait_all(procs: Sequence[NodeProcess], timeout: float) -> bool:
    """Wait until every process has exited, up to timeout [s]; True if all did."""
    deadline = time.monotonic() + timeout
    for p in procs:
        remaining = deadline - time.monotonic()
        if remaining <= 0 or p.wait(remaining) is None:
            return False
    return True
