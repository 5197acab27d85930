"""prosthesis_controller's per-tick reaction, without the transport (no rclpy node, no DDS).

`ProsthesisTick.on_input` collects each tick's inputs by stamp (/joint_states, the
prosthetic side's /foot_contact and /leg/joint_command) and, once a tick is complete, runs
the law (robian_control.prosthesis_law) and returns the tick's /prosthesis/command: a
sensor_msgs/JointState with the ankle pitch joint's name and its motor torque as effort
[N m], stamped with the tick. The prosthesis_controller node (over DDS) and the composed
runner (robian_control.composed) both call it, so that both give the same bag.

In real time the node passes every waiting input at once (`on_batch`): the newest complete
tick is answered, the older waiting ones are skipped and counted (`ticks`,
robian_msgs_py.realtime.NewestTicks), as gait_player, zmp_controller and gse_node do; a
controller behind the robot skips, it never works through a backlog. Lockstep answers
every tick in order (`on_input`).
"""

from __future__ import annotations

from robian_control.prosthesis_law import LawInput, ProsthesisLaw
from robian_msgs_py import contract
from robian_msgs_py import convert as cv
from robian_msgs_py.realtime import NewestTicks
from robian_sim.params import ParameterError
from robian_sim.prosthesis import prosthesis_of


def inputs_of(side: str) -> tuple[contract.Topic, ...]:
    """The topics the law of side's prosthesis reads each tick."""
    contact = contract.FOOT_CONTACT_LEFT if side == "left" else contract.FOOT_CONTACT_RIGHT
    return (contract.JOINT_STATES, contact, contract.LEG_COMMAND)


class ProsthesisTick:
    """The law of the powered prosthesis of the loaded parameter file params, on side
    ("left" | "right": the node's side parameter, checked against the file's)."""

    def __init__(self, params: dict, side: str):
        pros = prosthesis_of(params)
        if pros is None or pros["kind"] != "powered" or pros["side"] != side:
            have = "none" if pros is None else f"{pros['kind']} on the {pros['side']}"
            raise ParameterError(
                f"prosthesis_controller (side {side!r}) needs a powered prosthesis on that "
                f"side in the parameter file; it has {have}"
            )
        self.side = side
        self.joint = f"{side}_ankle_pitch"
        self.law = ProsthesisLaw(pros, float(params["body"]["mass"]))
        self.inputs = tuple(t.name for t in inputs_of(side))
        self.pending: dict[int, dict[str, object]] = {}
        self.dropped = 0  # incomplete ticks overtaken by a newer complete one
        self._index: dict[str, int] = {}
        # real time only (on_batch): the newest complete tick answered, older ones skipped
        self.ticks = NewestTicks()
        #: the first reception [ns, wall clock] of the last answered tick's inputs (on_batch)
        self.completed_t0_ns: int | None = None

    def _at(self, topic: str, names: list[str]) -> int:
        i = self._index.get(topic)
        if i is None or i >= len(names) or names[i] != self.joint:
            if self.joint not in names:
                raise ValueError(f"{topic} has no {self.joint!r}: {names}")
            i = self._index[topic] = names.index(self.joint)
        return i

    def law_input(self, slot: dict[str, object]) -> LawInput:
        """The law's inputs of one tick's messages (topic name -> message)."""
        js = slot[contract.JOINT_STATES.name]
        _, names, q, qd, _ = cv.joint_state_arrays(js)
        i = self._at(contract.JOINT_STATES.name, names)
        load = float(cv.wrench_array(slot[self.inputs[1]])[2])
        _, cnames, cq, cqd, _ = cv.joint_trajectory_arrays(slot[contract.LEG_COMMAND.name])
        j = self._at(contract.LEG_COMMAND.name, cnames)
        return LawInput(float(q[i]), float(qd[i]), load, float(cq[j]), float(cqd[j]))

    def on_input(self, topic: str, msg) -> list[tuple[str, object]]:
        """Take one input message; returns [(/prosthesis/command, message)] once its tick is
        complete ([] before)."""
        stamp = cv.time_to_ns(msg.header.stamp)
        slot = self.pending.setdefault(stamp, {})
        slot[topic] = msg
        if len(slot) != len(self.inputs):
            return []
        del self.pending[stamp]
        stale = [s for s in self.pending if s < stamp]
        for s in stale:
            del self.pending[s]
        self.dropped += len(stale)
        return self._command(stamp, slot)

    def on_batch(self, inputs: list[tuple[str, object, int]]) -> list[tuple[str, object]]:
        """Real time: every waiting input at once; the command of the newest complete tick.

        inputs: [(topic, message, received_ns [ns, wall clock])], all that waited in the
        queues. Inputs of ticks at or before the newest answered one are dropped (stale);
        only the newest complete tick runs the law, the older waiting ones are skipped
        (`ticks`) and their inputs dropped. [] when no tick is complete yet.
        """
        batch = ((t, cv.time_to_ns(m.header.stamp), m, r) for t, m, r in inputs)
        newest = self.ticks.take_newest(self.pending, batch, len(self.inputs))
        if newest is None:
            return []
        stamp, slot = newest
        self.completed_t0_ns = slot["t0"]
        return self._command(stamp, slot)

    def _command(self, stamp: int, slot: dict[str, object]) -> list[tuple[str, object]]:
        """The law's /prosthesis/command of one complete tick (slot: topic -> message)."""
        tau = self.law.command(self.law_input(slot))
        cmd = cv.joint_state_msg(stamp, [self.joint], [], [], [tau])
        return [(contract.PROSTHESIS_COMMAND.name, cmd)]
