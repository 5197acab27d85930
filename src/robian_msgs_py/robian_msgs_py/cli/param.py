"""`robian param list|get|set`: node parameters through their standard services.

The services are rcl_interfaces' ListParameters / GetParameters /
SetParameters that every rclpy and rclcpp node offers; output as `ros2 param`.
"""

from __future__ import annotations

import time

from robian_msgs_py.cli import graph
from robian_msgs_py.cli.common import CliError, parser
from robian_msgs_py.cli.node import full_node_names

#: How long to wait for a node to appear and for its parameter services [s].
DEFAULT_TIMEOUT_S = 5.0


def _absolute(name: str) -> str:
    return name if name.startswith("/") else "/" + name


def _wait_for_node(node, name: str, timeout: float) -> None:
    deadline = time.monotonic() + timeout
    while name not in full_node_names(node, include_hidden=True):
        if time.monotonic() >= deadline:
            raise CliError(f"Node not found: '{name}' (no such node within {timeout:g} s)")
        graph.pause()


def _call(node, future, timeout: float, what: str):
    import rclpy

    executor = rclpy.executors.SingleThreadedExecutor(context=node.context)
    executor.add_node(node)
    try:
        executor.spin_until_future_complete(future, timeout_sec=timeout)
    finally:
        executor.shutdown()
    if not future.done():
        raise CliError(f"{what}: no answer within {timeout:g} s")
    if future.exception() is not None:
        raise CliError(f"{what}: {future.exception()}")
    return future.result()


def _client(node, target: str, timeout: float):
    from rclpy.parameter_client import AsyncParameterClient

    client = AsyncParameterClient(node, target)
    if not client.wait_for_services(timeout_sec=timeout):
        raise CliError(f"node '{target}' offers no parameter services within {timeout:g} s")
    return client


def value_label(pvalue) -> tuple[str, object]:
    """ros2 param get's label and value for an rcl_interfaces/ParameterValue."""
    from rcl_interfaces.msg import ParameterType as T

    table = {
        T.PARAMETER_BOOL: ("Boolean value is:", "bool_value"),
        T.PARAMETER_INTEGER: ("Integer value is:", "integer_value"),
        T.PARAMETER_DOUBLE: ("Double value is:", "double_value"),
        T.PARAMETER_STRING: ("String value is:", "string_value"),
        T.PARAMETER_BYTE_ARRAY: ("Byte values are:", "byte_array_value"),
        T.PARAMETER_BOOL_ARRAY: ("Boolean values are:", "bool_array_value"),
        T.PARAMETER_INTEGER_ARRAY: ("Integer values are:", "integer_array_value"),
        T.PARAMETER_DOUBLE_ARRAY: ("Double values are:", "double_array_value"),
        T.PARAMETER_STRING_ARRAY: ("String values are:", "string_array_value"),
    }
    if pvalue.type == T.PARAMETER_NOT_SET:
        return "Parameter not set.", None
    if pvalue.type not in table:
        raise CliError(f"Unknown parameter type '{pvalue.type}'")
    label, attr = table[pvalue.type]
    value = getattr(pvalue, attr)
    if pvalue.type in (T.PARAMETER_INTEGER_ARRAY, T.PARAMETER_DOUBLE_ARRAY):
        value = list(value)  # array('d', ...) -> [..], as ros2 shows it
    return label, value


def main(argv: list[str], prog: str) -> int:
    """Entry point of `robian param`; returns the exit status."""
    p = parser(prog, "Various param related sub-commands (as ros2 param).")
    sub = p.add_subparsers(dest="cmd", metavar="{list,get,set}")
    sub.required = True
    lp = sub.add_parser("list", help="output a list of available parameters")
    lp.add_argument("node_name", help="name of the ROS node")
    lp.add_argument("--param-prefixes", nargs="+", default=[], help="only these prefixes")
    gp = sub.add_parser("get", help="get a parameter")
    gp.add_argument("node_name", help="name of the ROS node")
    gp.add_argument("name", help="name of the parameter")
    gp.add_argument("--hide-type", action="store_true", help="hide the type information")
    sp = sub.add_parser("set", help="set a parameter")
    sp.add_argument("node_name", help="name of the ROS node")
    sp.add_argument("parameter_name", help="name of the parameter")
    sp.add_argument("value", help="value of the parameter, in YAML (e.g. 2.5, true, '[1, 2]')")
    for q in (lp, gp, sp):
        q.add_argument(
            "--timeout",
            type=graph.positive_float,
            default=DEFAULT_TIMEOUT_S,
            help="wait this long for the node and its services [s] "
            f"(default {DEFAULT_TIMEOUT_S:g})",
        )
    args = p.parse_args(argv)
    target = _absolute(args.node_name)
    with graph.cli_node("param") as node:
        _wait_for_node(node, target, args.timeout)
        client = _client(node, target, args.timeout)
        if args.cmd == "list":
            result = _call(
                node,
                client.list_parameters(prefixes=args.param_prefixes),
                args.timeout,
                f"listing the parameters of '{target}'",
            )
            for name in sorted(result.result.names):
                print(f"  {name}")
            return 0
        if args.cmd == "get":
            result = _call(
                node, client.get_parameters([args.name]), args.timeout, f"getting {args.name!r}"
            )
            if not result.values:
                raise CliError(f"Parameter not set: {args.name!r} on '{target}'")
            label, value = value_label(result.values[0])
            if value is None:
                raise CliError(f"Parameter not set: {args.name!r} on '{target}'")
            print(value if args.hide_type else f"{label} {value}")
            return 0
        # set
        from rcl_interfaces.msg import Parameter
        from rclpy.parameter import get_parameter_value

        parameter = Parameter(
            name=args.parameter_name, value=get_parameter_value(string_value=args.value)
        )
        result = _call(
            node,
            client.set_parameters([parameter]),
            args.timeout,
            f"setting {args.parameter_name!r}",
        )
        outcome = result.results[0]
        if not outcome.successful:
            reason = f": {outcome.reason}" if outcome.reason else ""
            raise CliError(f"Setting parameter failed{reason}")
        print("Set parameter successful" + (f": {outcome.reason}" if outcome.reason else ""))
        return 0
