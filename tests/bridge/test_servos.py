"""The legs' servo buses over a pty: a simulated ICS 3.5 chain (one-wire, echo, answers with its
position, moves at the KRS-2572HV's speed) and the microcontroller relay's line protocol."""

from __future__ import annotations

import numpy as np
import pytest
from sim_hardware import SPEED_COUNTS_PER_S, IcsChain, LineRelay

from bridge.servos import (
    ics_parse_reply,
    ics_parse_write_reply,
    ics_position_command,
    ics_stretch_command,
)
from twin.errors import InputError
from twin.hardware import load_hardware
from twin.hardware.servo_out import ServoOutput, parse_spec


def test_ics_position_command_bytes_and_reply():
    # ICS 3.5 manual: 0x80 | id, then the position's two 7-bit halves (7500 = 58 * 128 + 76)
    assert ics_position_command(3, 7500) == bytes((0x83, 58, 76))
    assert ics_position_command(0, 11500) == bytes((0x80, 11500 >> 7, 11500 & 0x7F))
    assert ics_parse_reply(bytes((0x03, 58, 76)), 3) == 7500
    for bad in (bytes((0x04, 58, 76)), bytes((0x83, 58, 76)), bytes((3, 58))):
        with pytest.raises(ValueError):
            ics_parse_reply(bad, 3)
    for sid, pos in ((32, 7500), (0, 3499), (0, 11501)):
        with pytest.raises(ValueError):
            ics_position_command(sid, pos)


def test_ics_stretch_command_bytes_and_reply():
    # Kondo's ICS library (setStrc): 0xC0 | id, sub-command 1, the value; answered with bit 7 clear
    cmd = ics_stretch_command(2, 30)
    assert cmd == bytes((0xC2, 0x01, 30))
    assert ics_parse_write_reply(bytes((0x42, 0x01, 30)), cmd) == 30
    for bad in (bytes((0x43, 0x01, 30)), bytes((0x42, 0x02, 30)), bytes((0x42, 0x01))):
        with pytest.raises(ValueError):
            ics_parse_write_reply(bad, cmd)
    for sid, v in ((32, 30), (0, 0), (0, 128)):
        with pytest.raises(ValueError):
            ics_stretch_command(sid, v)


def test_the_stretch_is_written_at_start_and_checked(legs_cfg):
    hw = load_hardware()
    soft = hw.servos.ics.model_copy(update={"stretch": (20, 21, 22, 23)})
    with IcsChain() as chain:
        out = _out(chain.name, legs_cfg, ics=soft)
        try:
            out.start(np.zeros(4), 0)
            assert chain.stretch == {0: 20, 1: 21, 2: 22, 3: 23}
            assert out.command(np.zeros(4), 10_000).ok  # and the positions go on as before
        finally:
            out.close()
    with IcsChain() as chain:
        chain.silent.add(1)  # a servo that does not answer: the bridge does not start
        out = _out(chain.name, legs_cfg, ics=soft)
        try:
            with pytest.raises(InputError, match="stretch"):
                out.start(np.zeros(4), 0)
        finally:
            out.close()
    # none set (the default): the servos keep their own; outside 1-127 is bad config
    assert hw.servos.ics.stretch is None
    with pytest.raises(ValueError, match="stretch: each 1-127"):
        type(soft).model_validate(soft.model_dump() | {"stretch": (20, 0, 22, 23)})


# the simulated chain and relay are threads of this process: they answer when the interpreter
# lets them, not in a servo's 5 ms (hardware.yaml), so the tests wait generously; a peer that
# does not answer still faults, after it
REPLY_TIMEOUT_S = 0.5


def _out(name: str, legs_cfg, proto="ics", **servos):
    hw = load_hardware()
    cfg = hw.servos.model_copy(update={"reply_timeout_s": REPLY_TIMEOUT_S} | servos)
    return ServoOutput(f"{proto}:{name}", cfg, legs_cfg)


def test_ics_chain_over_a_pty_limits_and_rate(legs_cfg):
    with IcsChain() as chain:
        out = _out(chain.name, legs_cfg)
        try:
            out.start(np.zeros(4), 0)  # the free command reads where the servos are: centre
            assert out.sent_rad == pytest.approx(np.zeros(4), abs=1e-3)
            # far outside the joints' range and far faster than the servo: clipped and limited
            res = out.command(np.array([3.0, -3.0, 0.2, 0.0]), 10_000)
            assert res.ok, res.error
            step = out.max_rate_radps * 0.01
            assert out.sent_rad == pytest.approx([step, -step, step, 0.0])
            for k in range(2, 200):
                out.command(np.array([3.0, -3.0, 0.2, 0.0]), k * 10_000)
            lo, hi = legs_cfg.model.joint_range_rad
            assert out.sent_rad == pytest.approx([hi, lo, 0.2, 0.0])
            # every command the chain got is inside the joints' range in counts
            c_lo, c_hi = out.to_counts(np.array([lo] * 4))[0], out.to_counts(np.array([hi] * 4))[0]
            pos = [p for _, _, p in chain.log if p]
            assert min(pos) >= c_lo and max(pos) <= c_hi
            assert out.faults == 0 and out.commands == 199
        finally:
            out.close()


def test_ics_servo_moves_at_the_datasheet_speed(legs_cfg):
    """The servo on the test's own clock: commanded every 5 ms for 100 ms, it answers where
    it has got to at the datasheet's speed, one command behind (it moves toward the target
    it had)."""
    now = {"s": 0.0}
    with IcsChain(clock=lambda: now["s"]) as chain:
        out = _out(chain.name, legs_cfg, rate_limit_fraction=1.0)
        try:
            out.start(np.zeros(4), 0)
            target = np.array([1.0, 0.0, 0.0, 0.0])
            speed = SPEED_COUNTS_PER_S / out.counts_per_rad  # rad/s
            for k in range(1, 21):
                now["s"] = k * 0.005
                out.command(target, k * 5000)
            reported = out.reported_rad[0]
            # from its first command at 5 ms to 100 ms, at the speed (the counts rounded)
            assert reported == pytest.approx(speed * 0.095, abs=1.5 / out.counts_per_rad)
            assert reported < min(out.sent_rad[0], 1.0)  # behind its command
        finally:
            out.close()


def test_ics_faults_silent_garbled_and_no_echo(legs_cfg):
    with IcsChain() as chain:
        out = _out(chain.name, legs_cfg)
        try:
            out.start(np.zeros(4), 0)
            chain.silent.add(2)
            res = out.command(np.zeros(4), 10_000)
            assert not res.ok and "servo 2" in res.error and res.positions[2] is None
            assert res.positions[0] is not None  # the others still answer
            chain.silent.clear()
            chain.garble.add(1)
            res = out.command(np.zeros(4), 20_000)
            assert not res.ok and "not servo 1's" in res.error
            chain.garble.clear()
            assert out.command(np.zeros(4), 30_000).ok
            assert out.faults == 2
        finally:
            out.close()
    with IcsChain(echo=False) as chain:  # the bus has no echo but the config expects one
        out = _out(chain.name, legs_cfg)
        try:
            out.start(np.zeros(4), 0)
            assert not out.command(np.zeros(4), 10_000).ok
        finally:
            out.close()


def test_line_relay(legs_cfg):
    with LineRelay() as relay:
        out = _out(relay.name, legs_cfg, proto="line")
        try:
            out.start(np.zeros(4), 0)
            assert out.command(np.array([0.05, -0.05, 0.0, 0.01]), 10_000).ok
            assert relay.lines[-1] == "J 1 50 -50 0 10"
            relay.mute = True
            res = out.command(np.zeros(4), 20_000)
            assert not res.ok and "no answer" in res.error
        finally:
            out.close()


def test_servo_spec():
    assert parse_spec("ics:/dev/ttyUSB0", 115200) == ("ics", "/dev/ttyUSB0", 115200)
    assert parse_spec("line:/dev/ttyACM0,57600", 115200) == ("line", "/dev/ttyACM0", 57600)
    from twin.errors import InputError

    for bad in ("/dev/ttyUSB0", "dxl:/dev/x", "ics:", "ics:/dev/x,fast"):
        with pytest.raises(InputError, match="--servos"):
            parse_spec(bad, 115200)
