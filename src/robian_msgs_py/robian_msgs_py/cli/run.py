"""`robian run <package> <executable> [args]`: as `ros2 run`.

The executable is `<prefix>/lib/<package>/<executable>` with the prefix from
the ament index (ament_index_python.get_package_prefix), exactly as ros2run
resolves it; AMENT_PREFIX_PATH and PYTHONPATH of this workspace are set by the
dispatcher. The CLI process is then replaced by the executable (os.exec), so
signals reach it directly and its exit status is the command's.
"""

from __future__ import annotations

import argparse
import os
import shlex

from robian_msgs_py.cli.common import CliError, parser


def executable_paths(package: str) -> list[str]:
    """All executable files under <prefix>/lib/<package> (sorted, dot-folders skipped).

    Raises CliError "Package '<package>' not found" when the ament index does
    not know the package.
    """
    from ament_index_python.packages import PackageNotFoundError, get_package_prefix

    try:
        prefix = get_package_prefix(package)
    except (PackageNotFoundError, ValueError):
        raise CliError(f"Package '{package}' not found") from None
    base = os.path.join(prefix, "lib", package)
    found = []
    for dirpath, dirnames, filenames in os.walk(base):
        dirnames[:] = sorted(d for d in dirnames if not d.startswith("."))
        for filename in sorted(filenames):
            path = os.path.join(dirpath, filename)
            if os.access(path, os.X_OK):
                found.append(path)
    return found


def executable_path(package: str, executable: str) -> str:
    """The one executable of package named executable; CliError if none or several."""
    paths = executable_paths(package)
    matches = [p for p in paths if os.path.basename(p) == executable]
    if not matches:
        names = ", ".join(sorted({os.path.basename(p) for p in paths})) or "none"
        raise CliError(
            f"No executable found: {executable!r} in package '{package}' (executables: {names})"
        )
    if len(matches) > 1:
        raise CliError(f"Multiple executables found: {', '.join(matches)}")
    return matches[0]


def main(argv: list[str], prog: str) -> int:
    """Entry point of `robian run`; does not return when the executable starts."""
    p = parser(prog, "Run a package specific executable (as ros2 run).")
    p.add_argument(
        "--prefix",
        metavar="PREFIX",
        help="prefix command, which should go before the executable (e.g. 'gdb -ex run --args')",
    )
    p.add_argument("package_name", help="name of the ROS package")
    p.add_argument("executable_name", help="name of the executable")
    p.add_argument(
        "argv",
        nargs=argparse.REMAINDER,
        help="arguments to pass to the executable (--ros-args ...)",
    )
    args = p.parse_args(argv)
    path = executable_path(args.package_name, args.executable_name)
    cmd = [path, *args.argv]
    if args.prefix:
        cmd = shlex.split(args.prefix) + cmd
    try:
        os.execvp(cmd[0], cmd)
    except OSError as exc:
        raise CliError(f"cannot start {cmd[0]!r}: {exc.strerror}") from None
    return 1  # not reached
