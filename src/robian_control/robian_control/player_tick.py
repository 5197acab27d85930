"""gait_player's per-tick reaction, without the transport (no rclpy node, no DDS).

`GaitPlayerTick.on_state` answers one /joint_states message with the command
messages of the same stamp. The gait_player node (over DDS) and the composed runner
(robian_control.composed) both call it, so that both give the same bag bit for bit.
"""

from __future__ import annotations

from robian_control.player import PATTERNS, GaitPlayer
from robian_msgs_py import convert as cv


class GaitPlayerTick:
    """The gait laws' targets at the stamp of each state, as JointTrajectory messages.

    model: "robian16" | "human25"; pattern: one of robian_control.player.PATTERNS;
    gait_source: "normative" or a recording. The first state fixes the start
    posture the targets blend from (GaitPlayer.start_from).
    """

    def __init__(self, model: str, pattern: str, gait_source: str):
        if pattern not in PATTERNS:
            raise ValueError(f"parameter 'pattern' = {pattern!r}; allowed: {', '.join(PATTERNS)}")
        self.player = GaitPlayer(model, pattern, gait_source)
        self.started = False

    def on_state(self, msg) -> list[tuple[str, object]]:
        """(command topic, JointTrajectory) for one sensor_msgs/JointState."""
        stamp = cv.time_to_ns(msg.header.stamp)
        if not self.started:
            self.player.start_from(stamp * 1e-9, dict(zip(msg.name, msg.position, strict=True)))
            self.started = True
        return [
            (topic, cv.joint_trajectory_msg(stamp, tg.names, tg.q, tg.qd, tg.qdd))
            for topic, tg in self.player.targets(stamp * 1e-9).items()
        ]
