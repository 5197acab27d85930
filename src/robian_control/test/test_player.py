"""The gait player's core: laws by topic, and the blend from the measured start posture."""

from __future__ import annotations

import numpy as np
import pytest

from robian_control.player import START_BLEND_S, GaitPlayer
from robian_msgs_py import contract


@pytest.fixture(scope="module")
def player():
    return GaitPlayer("human25", "human", "normative")


def test_groups_and_names(player):
    tg = player.targets(2.5)
    assert set(tg) == {contract.LEG_COMMAND.name, contract.UPPER_COMMAND.name}
    assert tg[contract.LEG_COMMAND.name].names == contract.LEG_JOINTS
    assert tg[contract.UPPER_COMMAND.name].names == contract.UPPER_JOINTS


def test_start_blend_is_continuous_and_ends_on_the_laws():
    p = GaitPlayer("human25", "human", "normative")
    laws = p.targets(0.0)[contract.LEG_COMMAND.name]
    measured = {n: float(q) + 0.05 for n, q in zip(laws.names, laws.q, strict=True)}
    p.start_from(0.0, measured)
    leg = p.targets(0.0)[contract.LEG_COMMAND.name]
    np.testing.assert_allclose(leg.q, [measured[n] for n in leg.names], atol=1e-12)
    np.testing.assert_allclose(leg.qd, laws.qd, atol=1e-12)  # blend starts at rest
    after = p.targets(START_BLEND_S + 0.01)[contract.LEG_COMMAND.name]
    raw = GaitPlayer("human25", "human", "normative").targets(START_BLEND_S + 0.01)
    np.testing.assert_allclose(after.q, raw[contract.LEG_COMMAND.name].q, atol=1e-12)
    # velocity is the derivative of position through the blend
    t, h = 0.4, 1e-6
    qa = p.targets(t - h)[contract.LEG_COMMAND.name].q
    qb = p.targets(t + h)[contract.LEG_COMMAND.name].q
    np.testing.assert_allclose(
        (qb - qa) / (2 * h), p.targets(t)[contract.LEG_COMMAND.name].qd, atol=1e-5
    )


def test_bad_arguments():
    with pytest.raises(ValueError, match="pattern"):
        GaitPlayer("robian16", "dance")
    with pytest.raises(ValueError, match="model"):
        GaitPlayer("nao")
