"""ArduPilot's JSON physics interface as ArduPilot's SITL uses it, without ArduPilot: a client
here sends byte-exact servo packets (``struct.pack`` of SIM_JSON.h's two formats) over loopback
UDP to the real server stepping the real twin, and reads the replies the way SIM_JSON does."""

from __future__ import annotations

import json
import re
import socket
import struct

import pytest

from aero.controller import Mode, Setpoint
from bridge.ardupilot_json import (
    MAGIC_16,
    MAGIC_32,
    FdmState,
    JsonPhysicsServer,
    PacketError,
    encode_state,
    pack_servo_packet,
    parse_servo_packet,
)
from twin.errors import InputError
from twin.flights.ardupilot import ArduPilotPhysics, check_motor_map, load_ardupilot, param_file
from twin.robot import Robot
from twin.settings import load_setup, with_autopilot_rate

G = 9.80665
PWM_MIN = [1000] * 16  # ArduPilot disarmed: every motor at MOT_PWM_MIN
REPLY_TIMEOUT_S = 2.0  # bounds a test that waits for a reply; no figure depends on it
NO_REPLY_S = 0.1  # how long a client waits to see that no reply comes


def _packet16(frame_count: int, pwm, rate_hz: int = 1000) -> bytes:
    # SIM_JSON.h servo_packet_16: uint16 magic, frame_rate; uint32 frame_count; uint16 pwm[16]
    return struct.pack("<HHI16H", 18458, rate_hz, frame_count, *pwm)


def _packet32(frame_count: int, pwm, rate_hz: int = 1000) -> bytes:
    return struct.pack("<HHI32H", 29569, rate_hz, frame_count, *pwm)


def sim_json_read(reply: bytes) -> dict[str, list[float] | float]:
    """The reply as the older SIM_JSON parser reads it: the text between the last two newlines,
    each key found by ``strstr`` and its value read right after ``":`` (``atof``, or
    ``sscanf("[%f, %f, %f]")``, which takes no space before the bracket)."""
    text = reply.decode("ascii")
    assert text.startswith("\n") and text.endswith("\n") and text.count("\n") == 2
    row = text.split("\n")[1]
    out: dict[str, list[float] | float] = {}
    num = r"\s*([-+0-9.eE]+)"
    for section, key, vector in (
        ("", "timestamp", False),
        ("imu", "gyro", True),
        ("imu", "accel_body", True),
        ("", "position", True),
        ("", "attitude", True),
        ("", "velocity", True),
        ("", "rng_1", False),
    ):
        start = row.find(section) + len(section) + 1 if section else 0
        at = row.find(key, start)
        assert at >= 0, f"{key} missing"
        p = at + len(key) + 2
        if vector:
            m = re.compile(rf"\[{num},{num},{num}\]").match(row, p)
            assert m is not None, f"{key}: {row[p : p + 40]!r} is not [x,y,z] right after the colon"
            out[key] = [float(v) for v in m.groups()]
        else:
            m = re.compile(num).match(row, p)
            assert m is not None, key
            out[key] = float(m.group(1))
    return out


def _flat(reply: dict) -> list[float]:
    """Every number of a reply, in a fixed order."""
    out: list[float] = []
    for key in sorted(reply):
        v = reply[key]
        if isinstance(v, dict):
            out += _flat(v)
        elif isinstance(v, list):
            out += [float(x) for x in v]
        else:
            out.append(float(v))
    return out


@pytest.fixture(scope="module")
def physics():
    cfg, source = load_ardupilot()
    twin = Robot(with_autopilot_rate(load_setup(None), None), seed=0)  # ArduPilot's ticks
    return ArduPilotPhysics(twin, cfg, source)


class Client:
    """ArduPilot's side: sends packets, reads replies; the server answers between the two."""

    def __init__(self, server: JsonPhysicsServer):
        self.server = server
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.settimeout(REPLY_TIMEOUT_S)

    def send(self, data: bytes) -> bool:
        self.sock.sendto(data, self.server.address)
        return self.server.serve_once(REPLY_TIMEOUT_S)

    def exchange(self, data: bytes) -> bytes:
        assert self.send(data)
        reply, addr = self.sock.recvfrom(65536)
        assert addr == self.server.address
        return reply

    def no_reply(self) -> bool:
        self.sock.settimeout(NO_REPLY_S)
        try:
            self.sock.recvfrom(65536)
        except TimeoutError:
            return True
        finally:
            self.sock.settimeout(REPLY_TIMEOUT_S)
        return False

    def fly(self, first: int, n: int, pwm, rate_hz: int = 1000) -> dict:
        for k in range(first, first + n):
            reply = self.exchange(_packet16(k, pwm, rate_hz))
        return json.loads(reply)


@pytest.fixture
def client(physics):
    physics.reset()
    server = JsonPhysicsServer("127.0.0.1", 0, step=physics.step, reset=physics.reset)
    c = Client(server)
    yield c
    c.sock.close()
    server.close()


def test_both_packet_formats_are_sim_json_h_byte_for_byte():
    pwm16 = list(range(1000, 1016))
    pwm32 = list(range(1100, 1132))
    assert pack_servo_packet(400, 7, pwm16) == _packet16(7, pwm16, 400)
    assert pack_servo_packet(400, 7, pwm32) == _packet32(7, pwm32, 400)
    assert len(_packet16(0, pwm16)) == 40 and len(_packet32(0, pwm32)) == 72
    p = parse_servo_packet(_packet32(2**32 - 1, pwm32, 1200))
    assert (p.magic, p.frame_rate_hz, p.frame_count, p.pwm_us) == (
        MAGIC_32,
        1200,
        2**32 - 1,
        tuple(pwm32),
    )
    assert parse_servo_packet(_packet16(3, pwm16)).magic == MAGIC_16


def test_a_reply_at_rest_reads_as_sim_json_reads_it(client, physics):
    reply = client.fly(0, 200, PWM_MIN)  # on the rig, motors at min
    raw = client.exchange(_packet16(200, PWM_MIN))
    v = sim_json_read(raw)
    keys = {"timestamp", "imu", "position", "velocity", "attitude", "rng_1", "motor"}
    assert set(json.loads(raw)) == set(reply) == keys  # the same fields every frame
    ax, ay, az = v["accel_body"]
    roll, pitch, _ = v["attitude"]
    # specific force in FRD: -g along body z, and the small pitch the rig holds shows on x
    assert az == pytest.approx(-G, abs=0.02) and abs(ay) < 1e-6
    assert ax == pytest.approx(G * pitch, abs=2e-3) and abs(pitch) < 0.01 and abs(roll) < 1e-6
    assert max(abs(w) for w in v["gyro"]) < 1e-3
    # NED: the CG above the ground by the ride height and the lever, not moving
    n, e, d = v["position"]
    twin = physics.twin
    assert d == pytest.approx(-(twin.setup.twin.coupling.ride_height_m + twin.lever_m), abs=2e-3)
    assert abs(n) < 1e-3 and abs(e) < 1e-3
    assert max(abs(u) for u in v["velocity"]) < 1e-3
    assert v["rng_1"] == pytest.approx(-d, abs=1e-3)
    assert v["timestamp"] == pytest.approx(0.201, abs=1e-12)
    assert physics.held and physics.stand  # on the rig the legs stand


def test_thrust_lifts_the_robot_off_the_rig(client, physics):
    start = client.fly(0, 1, PWM_MIN)
    s = client.fly(1, 350, [1750] * 4 + [1000] * 12)
    assert not physics.held
    assert s["position"][2] < start["position"][2] - 0.01  # up, in NED
    assert s["velocity"][2] < -0.2
    assert s["imu"]["accel_body"][2] < -G - 2.0  # the rotors lift more than the weight
    assert max(s["motor"]["rpm"]) > 5000 and min(s["motor"]["rpm"]) > 5000
    assert physics.stand  # the feet off the ground: the legs hold the zero posture


@pytest.mark.parametrize(("rate_hz", "steps"), [(1000, 1), (500, 2), (250, 4)])
def test_lockstep_one_frame_per_new_packet(client, physics, rate_hz, steps):
    times = []
    for k in range(20):
        times.append(json.loads(client.exchange(_packet16(k, PWM_MIN, rate_hz)))["timestamp"])
        assert physics.twin.time_us == (k + 1) * steps * 1000
    assert times == pytest.approx([(k + 1) / rate_hz for k in range(20)], abs=1e-12)
    # no packet, no physics: the twin waits for ArduPilot
    t = physics.twin.time_us
    assert not client.server.serve_once(NO_REPLY_S)
    assert physics.twin.time_us == t


def test_a_repeated_frame_is_answered_again_not_stepped(client, physics):
    client.fly(0, 10, [1300] * 16)
    last = client.exchange(_packet16(10, [1300] * 16))
    t = physics.twin.time_us
    again = client.exchange(_packet16(10, [1900] * 16))  # ArduPilot re-sends its frame
    assert again == last and physics.twin.time_us == t
    assert client.server.counters.repeated == 1 and client.server.counters.frames == 11
    nxt = json.loads(client.exchange(_packet16(11, [1300] * 16)))
    assert nxt["timestamp"] == pytest.approx(0.012, abs=1e-12)


def test_a_lower_frame_count_is_a_restart_and_resets_the_twin(client, physics):
    first = json.loads(client.exchange(_packet16(0, PWM_MIN)))
    client.fly(1, 300, [1750] * 4 + [1000] * 12)
    assert not physics.held
    again = json.loads(client.exchange(_packet16(0, PWM_MIN)))  # ArduPilot restarted
    assert client.server.counters.restarts == 1
    assert again == first  # the same start, the same seed
    assert physics.held


def test_gaps_are_counted_and_stepped_once(client, physics):
    client.fly(0, 5, PWM_MIN)
    r = json.loads(client.exchange(_packet16(9, PWM_MIN)))  # frames 5-8 lost on the way
    assert client.server.counters.lost == 4
    assert r["timestamp"] == pytest.approx(0.006, abs=1e-12)


def test_the_32_channel_format_flies_the_same(client, physics):
    a = client.fly(0, 50, [1750] * 4 + [1000] * 12)
    physics.reset()
    client.server.last_frame = None
    for k in range(50):
        b = json.loads(client.exchange(_packet32(k, [1750] * 4 + [1000] * 28)))
    assert _flat(b) == pytest.approx(_flat(a), abs=1e-9)
    assert client.server.counters.by_channels == {16: 50, 32: 50}


@pytest.mark.parametrize(
    ("data", "reason"),
    [
        (b"\x1a\x48", "short"),  # half a header
        (struct.pack("<HHI16H", 12345, 1000, 0, *PWM_MIN), "bad_magic"),
        (_packet16(0, PWM_MIN)[:39], "short"),
        (_packet16(0, PWM_MIN) + b"\x00", "bad_length"),
        (_packet32(0, [1000] * 32)[:40], "short"),  # 32-channel magic, 16 channels of data
        (struct.pack("<HHI32H", 18458, 1000, 0, *([1000] * 32)), "bad_length"),
        (b"", "short"),
    ],
)
def test_malformed_packets_are_counted_never_answered(client, physics, data, reason):
    t = physics.twin.time_us
    assert not client.send(data)
    assert client.no_reply() and physics.twin.time_us == t
    assert client.server.counters.bad[reason] == 1 and client.server.counters.packets == 0
    # and the next good packet is served as if nothing had come
    r = json.loads(client.exchange(_packet16(0, PWM_MIN)))
    assert r["timestamp"] == pytest.approx(0.001, abs=1e-12)


def test_a_frame_rate_of_no_whole_number_of_steps_is_a_clear_error(client, physics):
    with pytest.raises(InputError, match=r"frame_rate: 1200 Hz .*SIM_RATE_HZ"):
        client.send(_packet16(0, PWM_MIN, 1200))  # SITL's default SIM_RATE_HZ
    with pytest.raises(InputError, match=r"frame_rate"):
        client.send(_packet16(0, PWM_MIN, 0))


def test_pwm_maps_to_duties_on_the_plant_rotors(physics):
    pwm = [1250, 2000, 1500, 0] + [1000] * 12  # motor 4 not output: 0 us
    assert physics.duties(pwm) == [0.25, 1.0, 0.5, 0.0]
    assert physics.duties([900, 2100, 1000, 2000] + [0] * 12) == [0.0, 1.0, 0.0, 1.0]


def test_a_motor_on_a_channel_the_packet_lacks_is_a_clear_error(physics):
    cfg, source = load_ardupilot()
    frame = list(cfg.motors.frame)
    frame[3] = frame[3].model_copy(update={"channel": 20})
    cfg = cfg.model_copy(update={"motors": cfg.motors.model_copy(update={"frame": frame})})
    p = ArduPilotPhysics(physics.twin, cfg, source)
    assert p.duties([1000] * 19 + [2000] + [1000] * 12)[3] == 1.0  # the 32-channel packet
    with pytest.raises(InputError, match=r"motors\.frame: channel 20 .* 16-channel"):
        p.duties(PWM_MIN)


def test_the_motor_map_is_checked_against_the_plant(physics):
    cfg, source = load_ardupilot()
    check_motor_map(cfg, physics.twin, source)  # the shipped one fits

    def with_frame(**change):
        frame = list(cfg.motors.frame)
        frame[0] = frame[0].model_copy(update=change)
        return cfg.model_copy(update={"motors": cfg.motors.model_copy(update={"frame": frame})})

    # motor 1 (front right) on the front-left rotor
    swapped = with_frame(rotor=2)
    swapped.motors.frame[2] = swapped.motors.frame[2].model_copy(update={"rotor": 0})
    with pytest.raises(InputError, match=r"motors\.frame\[0\]\.rotor: motor 1 is at 45 deg"):
        check_motor_map(swapped, physics.twin, source)
    with pytest.raises(InputError, match=r"motors\.frame\[0\]\.spin"):
        check_motor_map(with_frame(spin="cw"), physics.twin, source)
    with pytest.raises(InputError, match=r"motors\.frame: rotor \[1, 1, 2, 3\]"):
        check_motor_map(with_frame(rotor=1), physics.twin, source)


def test_a_state_that_sim_json_would_reject_is_not_sent():
    s = FdmState(0.0, (0, 0, 0), (0, 0, float("nan")), (0, 0, 0), (0, 0, 0), (0, 0, 0))
    with pytest.raises(ValueError, match="accel_body"):
        encode_state(s)
    with pytest.raises(PacketError):
        parse_servo_packet(b"\x00" * 40)


def test_an_autopilot_on_the_replies_alone_hovers_it_and_the_legs_walk(client, physics):
    """The far side as ArduPilot is: an autopilot that knows only the replies (here the twin's
    PX4-style controller, which the JSON path does not use otherwise) sends PWMs by ArduPilot's
    motor numbers.  A wrong frame, unit or motor order would flip it; it climbs level, and moved
    forward at the floor the onboard loop walks the legs."""
    fc = physics.twin.fc
    channel_of_rotor = {m.rotor: m.channel - 1 for m in physics.cfg.motors.frame}

    def pwm(duties) -> list[int]:
        out = [1000] * 16
        for rotor, d in enumerate(duties):
            out[channel_of_rotor[rotor]] = round(1000 + 1000 * d)  # MOT_PWM_MIN/MAX
        return out

    def readings(r) -> tuple[float, ...]:
        return (*r["position"], *r["velocity"], *r["attitude"], *r["imu"]["gyro"], 15.0, 0.0)

    r = client.fly(0, 1, PWM_MIN)
    fc.arm(readings(r))
    n0, e0, d0 = r["position"]
    sp = Setpoint(mode=Mode.POSITION, position_ned_m=(n0, e0, d0 - 0.3))
    k = 1
    for _ in range(3000):  # 3 s: take off towards 0.3 m above the start
        r = json.loads(client.exchange(_packet16(k, pwm(fc.update(readings(r), sp)))))
        k += 1
    assert not physics.held and physics.stand  # in the air the legs stand
    assert r["position"][2] < d0 - 0.1
    assert max(abs(a) for a in r["attitude"][:2]) < 0.02
    assert physics.walking_steps == 0
    for i in range(2000):  # back to the floor, then forward at 0.5 m/s
        t = i / 1000
        sp.position_ned_m = (n0 + 0.5 * max(0.0, t - 1.0), e0, d0)
        sp.velocity_ned_mps = (0.5 if t > 1.0 else 0.0, 0.0, 0.0)
        r = json.loads(client.exchange(_packet16(k, pwm(fc.update(readings(r), sp)))))
        k += 1
    assert physics.walking_steps > 0
    assert r["position"][0] > n0 + 0.1


def test_motors_off_the_rig_takes_the_robot_only_once_a_foot_is_down(client, physics):
    client.fly(0, 500, [1800] * 4 + [1000] * 12)  # lifted off, feet clear
    st = physics.twin.state
    assert not physics.held and not st.foot_contacts.any()
    climbing = client.fly(500, 1, PWM_MIN)["velocity"][2]  # motors off in the air
    r = client.fly(501, 200, PWM_MIN)  # the rotors spin down (0.17 s): it falls
    assert not physics.held and r["velocity"][2] > climbing + 0.5  # not held in the air
    k = 701
    while not physics.twin.state.foot_contacts.any() and k < 2000:
        client.fly(k, 1, PWM_MIN)
        k += 1
    assert k < 2000
    client.fly(k, 1, PWM_MIN)
    assert physics.held  # a foot down, disarmed: held where it stands


def test_the_param_file_matches_the_config():
    """What ArduPilot loads (``--add-param-file``) agrees with what the twin maps."""
    cfg, source = load_ardupilot()
    params: dict[str, float] = {}
    for line in param_file(cfg, source).read_text().splitlines():
        line = line.split("#", 1)[0].strip()
        if line:
            name, value = line.split()
            assert name not in params, f"{name} twice"
            params[name] = float(value)
    assert (params["FRAME_CLASS"], params["FRAME_TYPE"]) == (1, 1)  # quad, X
    assert params["MOT_PWM_MIN"] == cfg.motors.pwm_min_us
    assert params["MOT_PWM_MAX"] == cfg.motors.pwm_max_us
    assert params["RNGFND1_MAX"] == cfg.rangefinder.max_m
    # the frame rate SITL sends is a whole number of the plant's physics steps (its ticks: the
    # robot in lockstep with ArduPilot's loop)
    dt_us = load_setup(None).aero.dt_us
    assert (1e6 / params["SIM_RATE_HZ"]) % dt_us == 0
    assert params["SERVO_32_ENABLE"] == 0
