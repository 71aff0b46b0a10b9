"""The policy server and its client: schema checks, sync and realtime rounds, drops, reconnects, bad input."""

from __future__ import annotations

import pickle
import subprocess
import sys
import threading
import time
from collections import Counter
from pathlib import Path

import msgpack
import numpy as np
import pytest
import umsgpack
import zmq

import envs
from envs.actions import Action
from envs.field import MAX_TEAM_SIZE
from envs.observation import ObservationLayout
from envs.pettingzoo_env import TEAM_NAMES as ENV_TEAM_NAMES
from envs.scripted import scripted_team
from tactics import client as client_module
from tactics import protocol, serve
from tactics.client import TAKEN_RETRY_S, PolicyClient, RobotTakenError, act_all
from tactics.protocol import (
    MAX_MESSAGE_BYTES,
    MAX_TICKS_AHEAD,
    SCHEMA_VERSION,
    TEAM_NAMES,
    TICK_LIMIT,
    Bye,
    Command,
    ErrorReply,
    Hello,
    Observation,
    ProtocolError,
    Welcome,
    decode,
    encode,
)
from tactics.serve import PolicyServer, PortInUseError, resolve_policy

TEAM_SIZE = 4
ROBOTS = [(team, i) for team in TEAM_NAMES for i in range(TEAM_SIZE)]  # the policy's row order
STAY = int(Action.STAY)
WAIT_S = 10.0  # generous waits where the test does not measure the timing (a loaded 2-core machine)
FORMATION = scripted_team("formation")


@pytest.fixture(scope="module")
def rollout() -> list[np.ndarray]:
    """(8, 31) observations of 12 ticks of a self-play formation match, blue_0 .. red_3 (varied, realistic)."""
    env = envs.make("tactical", team_size=TEAM_SIZE, seed=3)
    obs, _ = env.reset(seed=3)
    frames = []
    for _ in range(12):
        x = np.stack([obs[a] for a in env.agents])
        frames.append(x)
        obs, *_ = env.step(dict(zip(env.agents, FORMATION.act(x).tolist(), strict=True)))
    return frames


@pytest.fixture
def start_server():
    servers = []

    def start(policy=FORMATION, **options) -> PolicyServer:
        server = PolicyServer(policy, port=0, team_size=TEAM_SIZE, **options).start()
        servers.append(server)
        return server

    yield start
    for server in servers:
        server.stop()


@pytest.fixture
def connect():
    clients = []

    def connect(server: PolicyServer, robots=ROBOTS, **options) -> list[PolicyClient]:
        options.setdefault("timeout_s", WAIT_S)
        made = [PolicyClient("127.0.0.1", server.port, i, team, **options) for team, i in robots]
        clients.extend(made)
        return made

    yield connect
    for c in clients:
        c.close()


class RawPeer:
    """A bare ZeroMQ socket that sends whatever bytes a test wants."""

    def __init__(self, port: int, kind: int = zmq.DEALER):
        self.socket = zmq.Context.instance().socket(kind)
        self.socket.setsockopt(zmq.LINGER, 0)
        self.socket.connect(f"tcp://127.0.0.1:{port}")

    def ask(self, *frames: bytes, timeout_s: float = WAIT_S):
        self.socket.send_multipart(list(frames))
        return self.reply(timeout_s)

    def reply(self, timeout_s: float = WAIT_S):
        if not self.socket.poll(int(timeout_s * 1000)):
            return None
        return decode(self.socket.recv())

    def close(self):
        self.socket.close()


def pack(**fields) -> bytes:
    return msgpack.packb({"v": SCHEMA_VERSION, **fields})


def obs_fields(values: np.ndarray, team="red", robot=3, tick=0) -> dict:
    return {"type": "obs", "team": team, "robot": robot, "tick": tick, "dtype": "f8",
            "obs": np.asarray(values, "<f8").tobytes()}


def assert_tick_served(clients, frames: np.ndarray, expected: np.ndarray, tick: int | None = None):
    """Every client gets the policy's own choice for its row (not a default) for these observations."""
    got = act_all(clients, frames, tick)
    np.testing.assert_array_equal(got, expected)
    assert all(c.last_command is not None and not c.last_command.default for c in clients)


# -- the schema ---------------------------------------------------------------------------------------------------


def test_shared_constants_match_their_sources():
    assert TEAM_NAMES == ENV_TEAM_NAMES
    assert client_module.DEFAULT_PORT == serve.DEFAULT_PORT
    assert protocol.PRIMITIVE_VALUES == tuple(int(a) for a in Action)
    assert 8 * ObservationLayout(MAX_TEAM_SIZE).size + 200 < MAX_MESSAGE_BYTES  # the largest real message fits


@pytest.mark.parametrize("message", [
    Hello("blue", 2, token="t"), Hello("red", 0), Bye("red", 3), Welcome("blue", 1, 4, "sync", 7, 50),
    Command("red", 2, 9, 3, default=False, next_tick=10), Command("blue", 0, 0, STAY, default=True),
    ErrorReply("oversized", "too long"),
])
def test_messages_round_trip(message):
    assert decode(encode(message)) == message


def test_the_wire_format_is_that_of_any_msgpack_encoder(rollout):
    """The C msgpack writes what u-msgpack-python wrote (robots built on another encoder keep working)."""
    examples = [Hello("blue", 2, token="t" * 40), Observation("red", 1, 2**40, rollout[0][5]),
                Observation("blue", 0, 3, rollout[0][0].astype(np.float32)), Bye("red", 3),
                Welcome("blue", 1, 4, "realtime", 70_000, 50), Command("red", 2, 9, 3, True, 10),
                ErrorReply("tick_ahead", "x" * 300)]
    for message in examples:
        data = encode(message)
        assert data == umsgpack.packb({"v": SCHEMA_VERSION, "type": message.type, **message.fields()})
        back = decode(umsgpack.packb(umsgpack.unpackb(data)))
        assert back.fields() == message.fields() if isinstance(message, Observation) else back == message


@pytest.mark.parametrize("dtype", [np.float32, np.float64])
def test_observation_round_trips_exactly_in_its_dtype(rollout, dtype):
    values = rollout[5][2].astype(dtype)
    back = decode(encode(Observation("blue", 2, 5, values)))
    assert (back.team, back.robot, back.tick) == ("blue", 2, 5)
    assert back.values.dtype == dtype
    np.testing.assert_array_equal(back.values, values)


class Evil:
    """A pickle that would create a file when unpickled."""

    def __init__(self, path):
        self.path = str(path)

    def __reduce__(self):
        return open, (self.path, "w")


GOOD_OBS = np.zeros(ObservationLayout(TEAM_SIZE).size)
BAD_PAYLOADS = {
    "garbage bytes": (b"\xc1\xff\x00garbage", "malformed"),
    "trailing bytes": (pack(type="hello", team="blue", robot=0) + b"\x00", "malformed"),
    "empty": (b"", "malformed"),
    "a list, not a map": (msgpack.packb([1, "hello"]), "malformed"),
    "a bare int": (msgpack.packb(7), "malformed"),
    "deep nesting": (b"\x91" * 3000 + b"\x00", "malformed"),
    "ext type": (msgpack.packb({"v": 1, "type": msgpack.ExtType(5, b"x")}), "malformed"),
    "empty ext": (b"\x81\xa1v\xc7\x00\x05", "malformed"),
    "timestamp": (msgpack.packb({"v": 1, "type": "hello", "team": msgpack.Timestamp(1, 0), "robot": 0}), "malformed"),
    "invalid utf-8": (b"\x84\xa1v\x01\xa4type\xa5hello\xa4team\xa2\xff\xfe\xa5robot\x00", "malformed"),
    "int map key": (msgpack.packb({"v": 1, "type": "hello", 7: 0}), "malformed"),
    "too many fields": (pack(type="hello", team="blue", robot=0, **{f"x{i}": i for i in range(protocol.MAX_ENTRIES)}),
                        "malformed"),
    "two messages": (pack(type="bye", team="blue", robot=0) * 2, "malformed"),
    "unknown type": (pack(type="teleport"), "malformed"),
    "robot is a string": (pack(type="hello", team="blue", robot="0"), "malformed"),
    "robot is a bool": (pack(type="hello", team="blue", robot=True), "malformed"),
    "team is an int": (pack(type="hello", team=0, robot=0), "malformed"),
    "token is an int": (pack(type="hello", team="blue", robot=0, token=5), "malformed"),
    "missing robot": (pack(type="hello", team="blue"), "malformed"),
    "negative tick": (pack(**{**obs_fields(GOOD_OBS), "tick": -1}), "malformed"),
    "float tick": (pack(**{**obs_fields(GOOD_OBS), "tick": 1.5}), "malformed"),
    "obs is a list": (pack(**{**obs_fields(GOOD_OBS), "obs": [0.0] * 31}), "malformed"),
    "bad dtype": (pack(**{**obs_fields(GOOD_OBS), "dtype": "i8"}), "bad_observation"),
    "partial float": (pack(**{**obs_fields(GOOD_OBS), "obs": b"\x00" * 13}), "bad_observation"),
    "nan": (pack(**obs_fields(np.full(31, np.nan))), "bad_observation"),
    "version 2": (msgpack.packb({"v": 2, "type": "hello", "team": "blue", "robot": 0}), "wrong_version"),
    "version '1'": (msgpack.packb({"v": "1", "type": "hello", "team": "blue", "robot": 0}), "wrong_version"),
    "no version": (msgpack.packb({"type": "hello", "team": "blue", "robot": 0}), "wrong_version"),
    "oversized": (pack(type="hello", team="blue", robot=0, token="x" * MAX_MESSAGE_BYTES), "oversized"),
}


@pytest.mark.parametrize("name", BAD_PAYLOADS)
def test_decode_refuses_bad_payloads_with_a_code(name):
    payload, code = BAD_PAYLOADS[name]
    with pytest.raises(ProtocolError) as caught:
        decode(payload)
    assert caught.value.code == code


def test_decode_never_unpickles(tmp_path):
    target = tmp_path / "created_by_unpickling"
    with pytest.raises(ProtocolError) as caught:
        decode(pickle.dumps(Evil(target)))
    assert caught.value.code == "malformed"
    assert not target.exists()


# -- bad input on the wire does not disturb the robots -------------------------------------------------------------

SEVEN = ROBOTS[:-1]  # all but red_3, which the raw peer may pose as


@pytest.mark.parametrize("name", ["garbage bytes", "a list, not a map", "robot is a string", "deep nesting",
                                  "version 2", "oversized", "unknown type"])
def test_bad_message_gets_an_error_reply_and_a_log_line_and_the_match_goes_on(
        start_server, connect, rollout, caplog, name):
    server = start_server()
    clients = connect(server, SEVEN)
    expected = [FORMATION.act(x)[:7] for x in rollout[:2]]
    assert_tick_served(clients, rollout[0][:7], expected[0])
    payload, code = BAD_PAYLOADS[name]
    raw = RawPeer(server.port)
    reply = raw.ask(payload)
    assert isinstance(reply, ErrorReply) and reply.code == code
    assert server.stats.rejected[code] == 1
    assert any(code in r.getMessage() and r.levelname == "WARNING" for r in caplog.records)
    assert_tick_served(clients, rollout[1][:7], expected[1])
    raw.close()


@pytest.mark.parametrize("case, code", [
    ("obs before hello", "not_registered"), ("unknown team", "unknown_robot"), ("robot index 4", "unknown_robot"),
    ("another robot's obs", "unknown_robot"), ("short obs", "bad_observation"), ("command from a robot", "malformed"),
])
def test_robot_level_errors_are_refused_without_disturbing_the_others(start_server, connect, rollout, case, code):
    server = start_server()
    clients = connect(server, SEVEN)
    raw = RawPeer(server.port)
    if case in ("another robot's obs", "short obs", "command from a robot"):
        assert isinstance(raw.ask(pack(type="hello", team="red", robot=3)), Welcome)
    payload = {
        "obs before hello": pack(**obs_fields(rollout[0][7])),
        "unknown team": pack(type="hello", team="green", robot=0),
        "robot index 4": pack(type="hello", team="blue", robot=TEAM_SIZE),
        "another robot's obs": pack(**obs_fields(rollout[0][0], team="blue", robot=0)),
        "short obs": pack(**obs_fields(rollout[0][7][:-1])),
        "command from a robot": encode(Command("red", 3, 0, STAY)),
    }[case]
    reply = raw.ask(payload)
    assert isinstance(reply, ErrorReply) and reply.code == code, reply
    raw.ask(encode(Bye("red", 3)), timeout_s=0.05)  # leaves the lock step (no reply to a bye)
    assert_tick_served(clients, rollout[0][:7], FORMATION.act(rollout[0])[:7])


def test_multi_frame_and_transport_oversized_messages_leave_the_server_serving(start_server, connect, rollout):
    server = start_server()
    clients = connect(server, SEVEN)
    raw = RawPeer(server.port)
    reply = raw.ask(b"one", b"two")
    assert isinstance(reply, ErrorReply) and reply.code == "malformed"
    raw.socket.send(b"\x00" * (serve.TRANSPORT_MAX_BYTES + 1))  # ZeroMQ drops this connection, unread
    assert_tick_served(clients, rollout[0][:7], FORMATION.act(rollout[0])[:7])
    raw.close()


def test_a_req_socket_can_register(start_server):
    server = start_server()
    raw = RawPeer(server.port, zmq.REQ)
    reply = raw.ask(encode(Hello("blue", 1)))
    assert isinstance(reply, Welcome) and (reply.team, reply.robot, reply.team_size) == ("blue", 1, TEAM_SIZE)
    raw.close()


# -- sync mode --------------------------------------------------------------------------------------------------


def test_sync_mode_gives_the_policys_own_commands_every_tick(start_server, connect, rollout):
    server = start_server()
    clients = connect(server)
    for tick, frame in enumerate(rollout):
        assert_tick_served(clients, frame, FORMATION.act(frame), tick)
    assert server.stats.rounds == len(rollout) and server.stats.commands == 8 * len(rollout)


def test_sync_mode_plays_a_different_policy_per_team(start_server, connect, rollout):
    chaser = scripted_team("chaser")
    server = start_server({"blue": FORMATION, "red": chaser})
    clients = connect(server)
    for frame in rollout[:4]:
        expected = np.concatenate([FORMATION.act(frame[:4]), chaser.act(frame[4:])])
        assert_tick_served(clients, frame, expected)


def test_a_robot_that_leaves_mid_match_does_not_hold_up_the_lock_step(start_server, connect, rollout):
    server = start_server()
    clients = connect(server)
    for frame in rollout[:3]:
        act_all(clients, frame)
    clients[2].close()  # blue_2 says bye
    others = clients[:2] + clients[3:]
    for frame in rollout[3:6]:
        rows = np.concatenate([frame[:2], rollout[2][2:3], frame[3:]])  # blue_2's row: its last observation
        assert_tick_served(others, np.delete(frame, 2, axis=0), np.delete(FORMATION.act(rows), 2))
    assert server.stats.dropped == 0


def test_sync_mode_drops_a_silent_robot_then_lets_it_back(start_server, connect, rollout):
    """The rule: a registered robot that sends nothing for sync_timeout_s of a round is dropped from the lock step;
    the others get their commands; its next observation makes its client say hello again."""
    server = start_server(sync_timeout_s=0.3)
    clients = connect(server)
    silent, others = clients[5], clients[:5] + clients[6:]
    for tick, frame in enumerate(rollout[:3]):
        expected = np.delete(FORMATION.act(frame), 5)  # red_1 never reported: its row is zeros
        rows = np.delete(frame, 5, axis=0)
        assert_tick_served(others, rows, expected)
        assert server.stats.dropped == 1, tick  # dropped once, in the first round; later rounds do not wait
    got = act_all(clients, rollout[3])  # red_1 is told it was dropped, says hello again and resends: too late
    np.testing.assert_array_equal(np.delete(got, 5), np.delete(FORMATION.act(rollout[3]), 5))
    assert got[5] == STAY and silent.last_command.default and silent.registrations == 2
    assert silent.tick == others[0].tick == 4  # caught up with the match
    for frame in rollout[4:6]:
        assert_tick_served(clients, frame, FORMATION.act(frame))
    assert server.stats.dropped == 1


def test_sync_mode_drops_an_abruptly_disconnected_robot_without_waiting_for_the_timeout(start_server, connect,
                                                                                       rollout):
    server = start_server(sync_timeout_s=WAIT_S)
    clients = connect(server)
    act_all(clients, rollout[0])
    clients[7]._socket.close(linger=0)  # red_3's process dies: no bye
    others = clients[:7]
    assert_tick_served(others, rollout[1][:7], FORMATION.act(np.concatenate([rollout[1][:7], rollout[0][7:]]))[:7])
    assert server.stats.gone == 1 and server.stats.dropped == 0  # found gone, not timed out
    (back,) = connect(server, [("red", 3)])  # red_3 restarts and reconnects
    assert_tick_served(others + [back], rollout[2], FORMATION.act(rollout[2]))


# -- realtime mode ----------------------------------------------------------------------------------------------


def test_realtime_silent_robot_others_get_commands_at_the_deadline(start_server, connect, rollout):
    server = start_server(mode="realtime", deadline_ms=50)
    clients = connect(server)
    silent, others = clients[6], clients[:6] + clients[7:]
    for tick, frame in enumerate(rollout[:4]):
        assert_tick_served(others, np.delete(frame, 6, axis=0), np.delete(FORMATION.act(frame), 6), tick)
    assert server.stats.rounds_by_deadline == 4 and server.stats.gone == 0  # alive, only slow: still registered
    late = silent.act(rollout[0][6])  # it wakes up, far behind: its tick 0 is over
    assert late == STAY and silent.last_command.default and server.stats.late == 1
    assert silent.tick == 4  # the command told it where the match is
    assert_tick_served(clients, rollout[4], FORMATION.act(rollout[4]), 4)
    assert server.stats.rounds_by_deadline == 4  # all 8 in time: no deadline wait


def test_realtime_robot_reconnects_after_dropping(start_server, connect, rollout):
    server = start_server(mode="realtime", deadline_ms=50)
    clients = connect(server)
    act_all(clients, rollout[0], 0)
    clients[1]._socket.close(linger=0)  # blue_1 drops
    others = clients[:1] + clients[2:]
    assert_tick_served(others, np.delete(rollout[1], 1, axis=0),
                       np.delete(FORMATION.act(np.concatenate([rollout[1][:1], rollout[0][1:2], rollout[1][2:]])), 1),
                       1)
    by_deadline = server.stats.rounds_by_deadline  # 0: its connection was found gone at the deadline
    assert by_deadline <= 1
    (back,) = connect(server, [("blue", 1)])
    assert back.tick == 2  # the welcome tells it where the match is
    team = clients[:1] + [back] + clients[2:]
    assert_tick_served(team, rollout[2], FORMATION.act(rollout[2]), 2)
    assert server.stats.rounds_by_deadline == by_deadline  # the new connection replaced the old: no more waiting
    assert server.stats.gone == 1


def test_realtime_a_dead_robot_stops_costing_the_others_their_deadline(start_server, connect, rollout, caplog):
    """blue_1's process dies without a bye: within a few rounds closed by the deadline the server finds its
    connection gone and unregisters it (a log line); later rounds close as soon as the others have reported."""
    server = start_server(mode="realtime", deadline_ms=100)
    clients = connect(server)
    act_all(clients, rollout[0], 0)
    clients[1]._socket.close(linger=0)  # blue_1's process dies: no bye, and it never reports again
    others = clients[:1] + clients[2:]

    def serve_others(tick: int) -> None:
        rows = np.concatenate([rollout[tick][:1], rollout[0][1:2], rollout[tick][2:]])  # blue_1: its last row
        assert_tick_served(others, np.delete(rollout[tick], 1, axis=0), np.delete(FORMATION.act(rows), 1), tick)

    tick = 1
    while server.stats.gone == 0 and tick <= 6:  # blue_1 is checked at deadlines, each LIVENESS_CHECK_INTERVAL_S
        serve_others(tick)
        tick += 1
    assert server.stats.gone == 1 and "blue_1's connection is gone" in caplog.text
    by_deadline = server.stats.rounds_by_deadline
    for later in range(tick, tick + 4):
        serve_others(later)
    assert server.stats.rounds_by_deadline == by_deadline  # no more waiting for blue_1


def test_realtime_later_tick_closes_the_open_round(start_server, connect, rollout):
    server = start_server(mode="realtime", deadline_ms=5_000)
    a, b = connect(server, [("blue", 0), ("blue", 1)])
    tick0 = a.send(rollout[0][0], 0)
    b.send(rollout[1][1], 1)  # b is a tick ahead: tick 0 closes for a at once, not after 5 s
    assert a.receive(tick0, timeout_s=WAIT_S) == FORMATION.act(rollout[0])[0]
    assert server.stats.rounds == 1


def test_eight_robots_at_the_decision_rate_all_get_their_commands_every_tick(start_server, rollout):
    """8 robots in their own threads send every 0.2 s; each gets the policy's command for every tick."""
    server = start_server(mode="realtime", deadline_ms=150)
    period_s, ticks = 0.2, 10
    got = {key: [] for key in ROBOTS}
    clients = [PolicyClient("127.0.0.1", server.port, i, team, timeout_s=WAIT_S) for team, i in ROBOTS]
    start_s = time.monotonic() + 0.2

    def robot(row: int):
        for tick in range(ticks):
            time.sleep(max(0.0, start_s + tick * period_s - time.monotonic()))
            primitive = clients[row].act(rollout[tick][row], tick)
            got[ROBOTS[row]].append((primitive, clients[row].last_command.default))

    threads = [threading.Thread(target=robot, args=(row,)) for row in range(8)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(WAIT_S + ticks * period_s)
    for c in clients:
        c.close()
    for row, key in enumerate(ROBOTS):
        assert got[key] == [(int(FORMATION.act(rollout[t])[row]), False) for t in range(ticks)], key
    assert server.stats.rounds == ticks and server.stats.rounds_by_deadline == 0


# -- the client -------------------------------------------------------------------------------------------------


class SlowPolicy:
    """STAYs after delay_s (a policy, or a server, that is too slow)."""

    def __init__(self, delay_s: float):
        self.delay_s = delay_s

    def act(self, observations):
        time.sleep(self.delay_s)
        return np.full(len(observations), int(Action.SHOOT))


def test_a_late_command_gives_stay_and_is_not_mistaken_for_the_next(start_server, connect, rollout):
    policy = SlowPolicy(0.5)
    server = start_server(policy, mode="realtime")
    (c,) = connect(server, [("blue", 0)], timeout_s=0.05)
    assert c.act(rollout[0][0]) == STAY and c.last_command is None and c.defaults == 1
    policy.delay_s = 0.0
    assert c.receive(c.send(rollout[1][0]), timeout_s=WAIT_S) == int(Action.SHOOT)  # tick 0's reply is skipped
    assert c.last_command.tick == 1


def test_client_says_hello_again_after_a_server_restart(start_server, connect, rollout):
    first = start_server()
    port = first.port
    (c,) = connect(first, [("red", 2)])
    assert c.act(rollout[0][6]) == FORMATION.act(rollout[0])[6]
    first.stop()
    second = PolicyServer(FORMATION, port=port, team_size=TEAM_SIZE).start()
    try:
        # The observation sent while reconnecting may reach the new server before the hello (it then gets the
        # safe STAY); by the next tick the robot is registered again and served by the policy.
        c.act(rollout[1][6])
        assert c.act(rollout[2][6]) == FORMATION.act(rollout[2])[6]
        assert c.registrations == 2 and not c.last_command.default
    finally:
        second.stop()


def test_a_failing_policy_gives_stay_and_the_server_goes_on(start_server, connect, rollout):
    class Broken:
        def act(self, observations):
            return np.full(len(observations), 9)  # not a primitive

    server = start_server(Broken())
    clients = connect(server, ROBOTS[:2])
    assert act_all(clients, rollout[0][:2]).tolist() == [STAY, STAY]
    assert all(c.last_command.default for c in clients) and server.stats.policy_failures == 1


def test_client_refuses_bad_observations_locally(start_server, connect, rollout):
    (c,) = connect(start_server(), [("blue", 0)])
    with pytest.raises(ValueError, match="6N"):
        c.act(rollout[0][0][:-2])
    with pytest.raises(ValueError, match="finite"):
        c.act(np.full(31, np.inf))


def test_client_errors_are_clear(start_server):
    server = start_server(token="s3cret")
    with pytest.raises(ConnectionError, match="no policy server"):
        PolicyClient("127.0.0.1", server.port + 1 if server.port < 65535 else 1, connect_timeout_s=0.3)
    with pytest.raises(PermissionError, match="bad_token"):
        PolicyClient("127.0.0.1", server.port, token="guess", connect_timeout_s=WAIT_S)
    with pytest.raises(PermissionError, match="bad_token"):
        PolicyClient("127.0.0.1", server.port, connect_timeout_s=WAIT_S)
    with pytest.raises(ValueError, match="unknown_robot"):
        PolicyClient("127.0.0.1", server.port, robot_id=7, token="s3cret", connect_timeout_s=WAIT_S)
    with PolicyClient("127.0.0.1", server.port, token="s3cret", connect_timeout_s=WAIT_S) as ok:
        assert ok.welcome.team_size == TEAM_SIZE
    with pytest.raises(ValueError, match="team"):
        PolicyClient("127.0.0.1", server.port, team="green")


# -- bad input to the server ------------------------------------------------------------------------------------


def test_port_in_use_is_a_clear_error_before_serving(start_server, capsys):
    server = start_server()
    with pytest.raises(PortInUseError, match="already in use"):
        PolicyServer(FORMATION, port=server.port).start()
    assert serve.main(["--policy", "static", "--port", str(server.port)]) == 2
    assert "already in use" in capsys.readouterr().err


def test_unknown_policy_lists_the_choices(capsys):
    with pytest.raises(ValueError, match="formation"):
        resolve_policy("mfac-nonexistent")
    assert serve.main(["--policy", "mfac-nonexistent", "--port", "0"]) == 2
    assert "static" in capsys.readouterr().err


def test_learned_policies_resolve_through_tactics_load_policy(monkeypatch, start_server, connect, rollout):
    import tactics

    learned = scripted_team("chaser")

    def load_policy(name):
        if name == "learned-gone":
            raise FileNotFoundError("models/learned-gone.pt")
        if name != "learned-x":
            raise ValueError(f"no model {name!r}; models: ['learned-x']")
        return learned

    monkeypatch.setattr(tactics, "load_policy", load_policy, raising=False)
    assert resolve_policy("learned-x") is learned
    with pytest.raises(ValueError, match=r"learned-y.*models: \['learned-x'\]"):
        resolve_policy("learned-y")
    with pytest.raises(ValueError, match=r"learned-gone\.pt.*scripted teams.*formation"):
        resolve_policy("learned-gone")
    clients = connect(start_server(resolve_policy("learned-x")))
    assert_tick_served(clients, rollout[2], learned.act(rollout[2]))


@pytest.mark.parametrize("options, match", [
    ({"host": "0.0.0.0"}, "token"), ({"port": 70000}, "port"), ({"mode": "fast"}, "mode"),
    ({"deadline_ms": 0}, "deadline"), ({"team_size": 0}, "team_size"), ({"policy": object()}, "act"),
    ({"policy": {"green": FORMATION}}, "teams"),
])
def test_bad_server_arguments_are_refused(options, match):
    options = {"policy": FORMATION, **options}
    with pytest.raises((ValueError, TypeError), match=match):
        PolicyServer(options.pop("policy"), **options)


def test_other_hosts_need_a_token(start_server, caplog):
    server = start_server(host="0.0.0.0", token="s3cret")
    assert "reachable from other hosts" in caplog.text
    with PolicyClient("127.0.0.1", server.port, token="s3cret", connect_timeout_s=WAIT_S) as c:
        assert c.registrations == 1


def test_command_line_server_serves_and_stops_on_sigterm():
    process = subprocess.Popen([sys.executable, "-m", "tactics.serve", "--policy", "static", "--port", "0",
                                "--mode", "realtime"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                               cwd=Path(__file__).resolve().parents[1])
    try:
        line = process.stdout.readline()
        assert line.startswith("serving static (realtime) on tcp://127.0.0.1:"), line + process.stderr.read()
        port = int(line.rsplit(":", 1)[1])
        with PolicyClient("127.0.0.1", port, 3, "red", timeout_s=WAIT_S, connect_timeout_s=WAIT_S) as c:
            assert c.act(np.zeros(31)) == STAY and not c.last_command.default
        process.terminate()
        assert process.wait(WAIT_S) == 0
    finally:
        process.kill()
        process.communicate()


# -- hostile robots ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize("mode", serve.MODES)
def test_a_tick_near_the_schema_limit_is_refused_and_the_match_goes_on(start_server, connect, rollout, mode):
    """A registered robot's tick 2**62 - 1 once moved the server's next tick past its own schema: every reply was
    unreadable and every robot got STAY until a restart."""
    server = start_server(mode=mode, deadline_ms=WAIT_S * 1000)
    clients = connect(server, SEVEN)
    raw = RawPeer(server.port)
    assert isinstance(raw.ask(pack(type="hello", team="red", robot=3)), Welcome)
    reply = raw.ask(pack(**obs_fields(rollout[0][7], tick=TICK_LIMIT - 1)))
    assert isinstance(reply, ErrorReply) and reply.code == "tick_ahead", reply
    for tick in range(2):
        raw.socket.send(pack(**obs_fields(rollout[tick][7], tick=tick)))
        assert_tick_served(clients, rollout[tick][:7], FORMATION.act(rollout[tick])[:7], tick)
        command = raw.reply()
        assert isinstance(command, Command) and command.next_tick == tick + 1
    raw.close()


def test_a_tick_may_run_ahead_by_the_bound_and_a_client_further_ahead_catches_up(start_server, connect, rollout):
    server = start_server()
    (c,) = connect(server, [("blue", 0)])
    expected = FORMATION.act(rollout[0])[0]
    assert c.act(rollout[0][0], MAX_TICKS_AHEAD) == expected and not c.last_command.default
    assert c.last_command.next_tick == MAX_TICKS_AHEAD + 1
    far = 2 * MAX_TICKS_AHEAD + 2  # one past the bound
    assert c.act(rollout[0][0], far) == expected and not c.last_command.default
    assert c.last_command.tick == MAX_TICKS_AHEAD + 1 and c.tick == MAX_TICKS_AHEAD + 2  # the welcome's tick
    assert server.stats.rejected["tick_ahead"] == 1 and c.registrations == 2


def test_a_second_connection_cannot_take_a_robot_that_a_live_one_holds(start_server, connect, rollout, caplog):
    server = start_server()
    (holder,) = connect(server, [("blue", 0)])
    raw = RawPeer(server.port)
    reply = raw.ask(encode(Hello("blue", 0)))
    assert isinstance(reply, ErrorReply) and reply.code == "robot_taken"
    assert any("robot_taken" in r.getMessage() and r.levelname == "WARNING" for r in caplog.records)
    with pytest.raises(RobotTakenError, match="robot_taken"):  # tried again, while the holder lives: refused
        PolicyClient("127.0.0.1", server.port, 0, "blue", connect_timeout_s=3 * TAKEN_RETRY_S)
    assert_tick_served([holder], rollout[0][:1], FORMATION.act(rollout[0])[:1])  # it ignored the checks' welcomes
    assert isinstance(raw.ask(encode(Hello("red", 3))), Welcome)
    assert raw.ask(encode(Hello("blue", 0))).code == "robot_taken"  # refused: and it still holds red_3
    raw.socket.send(pack(**obs_fields(rollout[1][7], tick=1)))
    assert_tick_served([holder], rollout[1][:1], FORMATION.act(rollout[1])[:1])  # closed with red_3's report
    assert isinstance(raw.reply(), Command)
    holder.close()  # bye frees blue_0
    (back,) = connect(server, [("blue", 0)])
    assert back.registrations == 1
    raw.close()


def test_a_robot_whose_process_died_gets_its_robot_back_from_a_new_connection(start_server, connect, rollout):
    server = start_server()
    clients = connect(server, ROBOTS[:2])
    act_all(clients, rollout[0][:2])
    clients[1]._socket.close(linger=0)  # blue_1's process dies: no bye; it restarts at once
    (back,) = connect(server, [("blue", 1)])
    assert_tick_served([clients[0], back], rollout[1][:2], FORMATION.act(rollout[1])[:2])
    assert server.stats.dropped == 0  # no lock-step timeout waited for


def test_with_a_token_a_hello_takes_a_robot_over_with_a_log_line(start_server, connect, rollout, caplog):
    server = start_server(token="s3cret")
    connect(server, [("red", 0)], token="s3cret")
    (new,) = connect(server, [("red", 0)], token="s3cret")
    assert "red_0 taken over by a new connection" in caplog.text
    assert_tick_served([new], rollout[0][4:5], FORMATION.act(rollout[0])[4:5])


# -- fuzz: hostile connections beside a match ---------------------------------------------------------------------

FUZZ_TICKS = 40
FUZZ_BURST = 6  # hostile messages before each good robot's observation
JUNK = [None, True, -1, 2**63, 1.5, "", "x" * 3000, b"\x00" * 9, [1, 2], {"a": 1}, "blue", "obs", 7]


class HostileTraffic:
    """Seeded hostile messages: random bytes, truncated or mistyped msgpack, bad ticks, other robots' identities,
    hello floods, byes for others, observations from connections that hold no robot, known-bad payloads."""

    def __init__(self, seed: int, row: np.ndarray):
        self.rng = np.random.default_rng(seed)
        self.row = row
        self.kinds = [self.random_bytes, self.truncated, self.mistyped, self.bad_tick, self.hello, self.hello,
                      self.bye, self.obs, self.server_message, self.known_bad]

    def frames(self, tick: int) -> list[bytes]:
        """One message (sometimes several frames) as a hostile connection sends it."""
        payload = self.kinds[self.rng.integers(len(self.kinds))](tick)
        return [payload, payload] if self.rng.random() < 0.03 else [payload]

    def robot(self) -> tuple[str, int]:
        if self.rng.random() < 0.8:
            return ROBOTS[self.rng.integers(len(ROBOTS))]
        return str(self.rng.choice(["green", "", "blue\n"])), int(self.rng.integers(-3, 10_003))

    def valid(self, tick: int) -> dict:
        team, robot = self.robot()
        return {"type": str(self.rng.choice(["hello", "obs", "bye"])), "team": team, "robot": robot, "tick": tick,
                "dtype": "f8", "obs": self.row.astype("<f8").tobytes(), "token": None}

    def random_bytes(self, tick):
        return self.rng.bytes(int(self.rng.integers(0, 200)))

    def truncated(self, tick):
        data = pack(**self.valid(tick))
        return data[:self.rng.integers(len(data))]

    def mistyped(self, tick):
        fields = self.valid(tick)
        fields[str(self.rng.choice(list(fields)))] = JUNK[self.rng.integers(len(JUNK))]
        return pack(**fields)

    def bad_tick(self, tick):
        bad = [-1, -2**63, TICK_LIMIT - 1, TICK_LIMIT, 2**64 - 1, tick + MAX_TICKS_AHEAD + 1, tick + 10**9]
        team, robot = self.robot()
        return pack(**obs_fields(self.row, team, robot, tick=bad[self.rng.integers(len(bad))]))

    def hello(self, tick):
        team, robot = self.robot()
        return pack(type="hello", team=team, robot=robot, token=str(self.rng.choice(["", "guess", "s3cret"])))

    def bye(self, tick):
        return pack(type="bye", team=self.robot()[0], robot=self.robot()[1])

    def obs(self, tick):
        team, robot = self.robot()
        return pack(**obs_fields(self.row, team, robot, tick=tick + int(self.rng.integers(-2, 3))))

    def server_message(self, tick):
        team, robot = ROBOTS[self.rng.integers(len(ROBOTS))]
        return encode([Welcome(team, robot, TEAM_SIZE, "sync", tick, 5), Command(team, robot, tick, 0, False, tick),
                       ErrorReply("malformed", "x")][self.rng.integers(3)])

    def known_bad(self, tick):
        return list(BAD_PAYLOADS.values())[self.rng.integers(len(BAD_PAYLOADS))][0]


class Insider:
    """A hostile connection that holds red_3: it reports every tick, as the lock step needs, and meanwhile sends
    well-formed messages that must be refused (ticks past the bound, other robots' identities, hellos and byes for
    others, observations of the wrong length) or that change nothing for the others (late ticks, hello again)."""

    def __init__(self, port: int, seed: int, mode: str):
        self.peer = RawPeer(port)
        self.rng = np.random.default_rng(seed)
        self.mode = mode
        self.tick = 0  # the tick the server expects, from its commands
        self.replies: list = []
        assert isinstance(self.peer.ask(pack(type="hello", team="red", robot=3)), Welcome)

    def hostile(self, row: np.ndarray) -> None:
        other_team, other = ROBOTS[self.rng.integers(7)]
        choices = [pack(**obs_fields(row, tick=self.tick + MAX_TICKS_AHEAD + 1 + int(self.rng.integers(10**6)))),
                   pack(**obs_fields(row, other_team, other, tick=self.tick)),
                   pack(type="hello", team=other_team, robot=other), pack(type="bye", team=other_team, robot=other),
                   pack(**obs_fields(row[:-1], tick=self.tick)), pack(type="hello", team="red", robot=3)]
        if self.tick:
            choices.append(pack(**obs_fields(row, tick=int(self.rng.integers(self.tick)))))  # late: STAY at once
        self.peer.socket.send(choices[self.rng.integers(len(choices))])

    def report(self, row: np.ndarray) -> None:
        ahead = int(self.rng.integers(MAX_TICKS_AHEAD + 1)) if self.mode == "sync" and self.rng.random() < 0.3 else 0
        self.reported = self.tick + ahead  # sync: a lawful jump of the clock; realtime: that would close rounds early
        self.peer.socket.send(pack(**obs_fields(row, tick=self.reported)))

    def await_command(self) -> None:
        while True:
            reply = self.peer.reply()  # every reply must decode
            self.replies.append(reply)
            if isinstance(reply, Command) and reply.tick == self.reported:
                self.tick = reply.next_tick
                return


def drain(sockets, replies: list, timeout_ms: int = 0) -> None:
    """Every reply waiting on the hostile sockets, decoded (the server never sends one that does not decode)."""
    for sock in sockets:
        while sock.poll(timeout_ms):
            replies.append(decode(sock.recv_multipart()[-1]))


@pytest.mark.parametrize("mode", serve.MODES)
def test_fuzz_hostile_connections_never_disturb_a_match(start_server, connect, rollout, mode):
    """Thousands of seeded hostile messages from several connections (one of them holding red_3, one never
    reading, some replaced mid-match) interleaved with 7 good robots: each of them gets the policy's own command
    for every tick, in time."""
    server = start_server(mode=mode, deadline_ms=WAIT_S * 1000, sync_timeout_s=WAIT_S)
    good = connect(server, SEVEN, timeout_s=None)  # the server's own deadline
    insider = Insider(server.port, seed=1, mode=mode)
    traffic = HostileTraffic(seed=2, row=rollout[0][7])
    hostile = [RawPeer(server.port).socket for _ in range(3)]
    deaf = RawPeer(server.port).socket  # never reads its replies
    replies, sent = [], 0
    for tick in range(FUZZ_TICKS):
        frame = rollout[tick % len(rollout)]
        ticks = []
        for client, row in zip(good, frame, strict=False):
            for _ in range(FUZZ_BURST):
                sock = (hostile + [deaf])[traffic.rng.integers(4)]
                sock.send_multipart(traffic.frames(client.tick))
                sent += 1
            ticks.append(client.send(row))
            insider.hostile(frame[7])
        insider.report(frame[7])
        got = [client.receive(t) for client, t in zip(good, ticks, strict=True)]
        np.testing.assert_array_equal(got, FORMATION.act(frame)[:7], err_msg=f"tick {tick}")
        assert not any(c.last_command.default for c in good), tick
        insider.await_command()
        drain(hostile, replies)
        if tick % 8 == 7:  # a hostile connection goes and a new one comes (a new routing id)
            hostile[0].close(linger=0)
            hostile[0] = RawPeer(server.port).socket
    drain(hostile, replies, timeout_ms=200)
    assert sent + 8 * FUZZ_TICKS > 1000
    assert server.stats.rounds == FUZZ_TICKS
    codes = Counter(r.code for r in replies + insider.replies if isinstance(r, ErrorReply))
    assert set(codes) >= {"malformed", "oversized", "wrong_version", "unknown_robot", "robot_taken", "not_registered",
                          "bad_observation"}, codes
    assert Counter(r.code for r in insider.replies if isinstance(r, ErrorReply))["tick_ahead"] > 0
    for sock in hostile + [deaf]:
        sock.close(linger=0)
