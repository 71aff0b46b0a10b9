"""The robot side of the policy server: PolicyClient(host, port, robot_id, team).act(observation) -> primitive.

One DEALER socket per robot (`tactics.serve` explains the pattern). act() sends the observation and waits up to
timeout_s for this tick's command; a late or missing command gives the safe default STAY, never an exception.
If the server forgot the robot (it restarted, or dropped it from a lock step) the client says hello again and
resends, within the same wait; if the server found its tick too far ahead (tick_ahead) it says hello again and
resends with the tick the welcome names. Robots stepped by one thread use act_all, which sends every robot's
observation before waiting for any command (in sync mode the server answers no robot before all have reported).

A client is used by one thread at a time (ZeroMQ sockets are not thread-safe).
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import replace

import numpy as np
import zmq

from .protocol import (
    LIVENESS_CHECK_INTERVAL_S,
    SAFE_DEFAULT,
    TEAM_NAMES,
    Bye,
    Command,
    ErrorReply,
    Hello,
    Message,
    Observation,
    ProtocolError,
    Welcome,
    check_observation,
    decode,
    encode,
    robot_name,
)

LOG = logging.getLogger("tactics.client")
DEFAULT_PORT = 5580  # = tactics.serve.DEFAULT_PORT (tested)
CONNECT_TIMEOUT_S = 5.0  # the first hello waits this long for a welcome [s]
REPLY_MARGIN_S = 0.05  # with timeout_s=None, act waits the server's per-tick limit plus this [s]
RECONNECT_IVL_MS = 50  # DEALER's first retry after losing the server [ms] (doubling up to 1 s)
# A refused first hello (robot_taken: the server still sees the robot's old connection, e.g. of this robot's
# process before it restarted) is sent again this often until connect_timeout_s [s]; longer than the server's
# LIVENESS_CHECK_INTERVAL_S, so that each try gets a fresh check.
TAKEN_RETRY_S = 2 * LIVENESS_CHECK_INTERVAL_S


class RobotTakenError(PermissionError):
    """The server refused the hello: another live connection holds this robot (robot_taken)."""


class PolicyClient:
    """One robot's connection to a policy server. Raises at construction if no server welcomes it (ConnectionError),
    the token is wrong (PermissionError), another live connection holds the robot (RobotTakenError, a
    PermissionError, after retrying until connect_timeout_s) or the robot is not served there (ValueError); after
    that act() never raises for the server's sake: it returns STAY when no command comes in time.

    timeout_s: how long act waits for a command [s]; None: the server's deadline (realtime) or lock-step timeout
    (sync), from its welcome, plus REPLY_MARGIN_S.
    """

    def __init__(self, host: str = "127.0.0.1", port: int = DEFAULT_PORT, robot_id: int = 0, team: str = "blue",
                 token: str | None = None, timeout_s: float | None = None,
                 connect_timeout_s: float = CONNECT_TIMEOUT_S):
        if team not in TEAM_NAMES:
            raise ValueError(f"team must be one of {list(TEAM_NAMES)}, got {team!r}")
        if isinstance(robot_id, bool) or not isinstance(robot_id, int) or robot_id < 0:
            raise ValueError(f"robot_id must be an int >= 0, got {robot_id!r}")
        self.host, self.port, self.robot_id, self.team, self.token = host, port, robot_id, team, token
        self.name = robot_name(team, robot_id)
        self.endpoint = f"tcp://{f'[{host}]' if ':' in host else host}:{port}"
        self.last_command: Command | None = None  # the latest command received (None after a timeout)
        self.defaults = 0  # act calls that ended in STAY without the policy's choice (timeout, error, late)
        self.registrations = 0  # welcomes received (more than 1: the client said hello again)
        self._pending: Observation | None = None  # the observation waiting for its command
        self._socket = self._open_socket()
        try:
            self.welcome = self._first_register(time.monotonic() + connect_timeout_s)
        except Exception:
            self._socket.close(linger=0)
            raise
        self.team_size = self.welcome.team_size
        self.timeout_s = timeout_s if timeout_s is not None else self.welcome.wait_ms / 1000.0 + REPLY_MARGIN_S
        self.tick = self.welcome.tick  # the next tick act() sends when not told one

    def _open_socket(self) -> zmq.Socket:
        sock = zmq.Context.instance().socket(zmq.DEALER)
        sock.setsockopt(zmq.LINGER, 0)
        sock.setsockopt(zmq.IMMEDIATE, 1)  # queue nothing for a server that is not there
        sock.setsockopt(zmq.RECONNECT_IVL, RECONNECT_IVL_MS)
        sock.setsockopt(zmq.RECONNECT_IVL_MAX, 1000)
        sock.ipv6 = ":" in self.host
        sock.connect(self.endpoint)
        return sock

    # -- registration -----------------------------------------------------------------------------------------

    def _first_register(self, deadline_s: float) -> Welcome:
        """_register, tried again every TAKEN_RETRY_S while the server still sees this robot's old connection."""
        while True:
            try:
                return self._register(deadline_s)
            except RobotTakenError as error:
                if time.monotonic() + TAKEN_RETRY_S > deadline_s:
                    raise
                LOG.info("%s: %s; trying again", self.name, error)
                time.sleep(TAKEN_RETRY_S)

    def _register(self, deadline_s: float) -> Welcome:
        """Say hello and wait for the welcome; raise (ConnectionError, PermissionError, ValueError) if none."""
        if not self._send(encode(Hello(self.team, self.robot_id, self.token)), deadline_s):
            raise ConnectionError(self._no_server_message())
        reply = self._await(lambda m: isinstance(m, Welcome), deadline_s)
        if reply is None:
            raise ConnectionError(self._no_server_message())
        if isinstance(reply, ErrorReply):
            raise _registration_error(reply, self.name, self.endpoint)
        self.registrations += 1
        return reply

    def _no_server_message(self) -> str:
        return (f"no policy server welcomed {self.name} at {self.endpoint}; start one with "
                f"python -m tactics.serve --policy NAME --port {self.port}")

    # -- acting -----------------------------------------------------------------------------------------------

    def act(self, observation: np.ndarray, tick: int | None = None) -> int:
        """This tick's primitive for the observation (6N + 7 floats), or STAY if none comes within timeout_s."""
        return self.receive(self.send(observation, tick))

    def send(self, observation: np.ndarray, tick: int | None = None) -> int:
        """Send the observation for tick (default: the next one) without waiting; returns the tick."""
        values = np.asarray(observation)
        values = values.astype(np.float64) if values.dtype not in (np.float32, np.float64) else values
        try:
            check_observation(values, self.team_size)
        except ProtocolError as error:
            raise ValueError(f"{self.name}: {error.message}") from None
        if not np.isfinite(values).all():
            raise ValueError(f"{self.name}: observation has values that are not finite")
        tick = self.tick if tick is None else int(tick)
        self.tick = tick + 1
        self._pending = Observation(self.team, self.robot_id, tick, values)
        self._send(encode(self._pending), time.monotonic() + self.timeout_s)
        return tick

    def receive(self, tick: int, timeout_s: float | None = None) -> int:
        """The command for tick sent by send(), or STAY after timeout_s (default self.timeout_s)."""
        deadline_s = time.monotonic() + (self.timeout_s if timeout_s is None else timeout_s)
        resyncs = {"not_registered", "tick_ahead"}  # each once per tick: hello again, resend
        while True:
            reply = self._await(lambda m, t=tick: isinstance(m, Command) and m.tick == t, deadline_s)
            if isinstance(reply, ErrorReply) and reply.code in resyncs:
                resyncs.discard(reply.code)
                tick = self._register_again(deadline_s, retick=reply.code == "tick_ahead")
                if tick is not None:
                    continue
                reply = None
            return self._primitive_of(reply)

    def _register_again(self, deadline_s: float, retick: bool) -> int | None:
        """Hello, then resend the pending observation (with the welcome's tick if retick); its tick, or None if that
        did not work before the deadline."""
        LOG.info("%s: %s; saying hello again", self.name, "the server expects an earlier tick" if retick else
                 "the server does not know this robot")
        try:
            welcome = self._register(deadline_s)
        except (ConnectionError, PermissionError, ValueError, RuntimeError) as error:
            LOG.warning("%s: hello again failed: %s", self.name, error)
            return None
        if self._pending is None:
            return None
        if retick:
            self._pending = replace(self._pending, tick=welcome.tick)
            self.tick = welcome.tick + 1
        else:
            self.tick = max(self.tick, welcome.tick)
        return self._pending.tick if self._send(encode(self._pending), deadline_s) else None

    def _primitive_of(self, reply: Message | None) -> int:
        if isinstance(reply, Command):
            self.last_command = reply
            self.tick = max(self.tick, reply.next_tick)  # a robot that fell behind catches up
            self.defaults += reply.default
            return reply.primitive
        self.last_command = None
        self.defaults += 1
        if isinstance(reply, ErrorReply):
            LOG.warning("%s: the server refused the observation: %s: %s", self.name, reply.code, reply.message)
        return SAFE_DEFAULT

    # -- socket -----------------------------------------------------------------------------------------------

    def _send(self, data: bytes, deadline_s: float) -> bool:
        """Send once the server is connected, waiting until deadline_s; False if it never was."""
        try:
            self._socket.send(data, zmq.NOBLOCK)  # connected: no poll first (one socket call less each tick)
            return True
        except zmq.Again:
            pass
        if not self._socket.poll(_remaining_ms(deadline_s), zmq.POLLOUT):
            return False
        try:
            self._socket.send(data, zmq.NOBLOCK)
        except zmq.Again:
            return False
        return True

    def _await(self, wanted: Callable[[Message], bool], deadline_s: float) -> Message | None:
        """The first wanted message or error reply before deadline_s (others, e.g. stale commands, are skipped)."""
        while True:
            try:
                data = self._socket.recv(zmq.NOBLOCK)  # in act_all, most replies are waiting already
            except zmq.Again:
                remaining_ms = _remaining_ms(deadline_s)
                if remaining_ms <= 0 or not self._socket.poll(remaining_ms, zmq.POLLIN):
                    return None
                continue
            try:
                message = decode(data)
            except ProtocolError as error:
                LOG.warning("%s: unreadable reply from the server: %s", self.name, error)
                message = None
            if isinstance(message, ErrorReply) or (message is not None and wanted(message)):
                return message
            if _remaining_ms(deadline_s) <= 0:
                return None

    def close(self) -> None:
        """Say bye (so that a lock step stops waiting for this robot) and close the socket (idempotent)."""
        if self._socket.closed:
            return
        try:
            self._socket.send(encode(Bye(self.team, self.robot_id)), zmq.NOBLOCK)
        except zmq.ZMQError:
            pass
        self._socket.close(linger=100)

    def __enter__(self) -> PolicyClient:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _remaining_ms(deadline_s: float) -> int:
    return max(0, math.ceil((deadline_s - time.monotonic()) * 1000.0))


def _registration_error(reply: ErrorReply, name: str, endpoint: str) -> Exception:
    text = f"{endpoint} refused {name}: {reply.code}: {reply.message}"
    if reply.code == "robot_taken":
        return RobotTakenError(f"{text} (close that client first: bye frees the robot)")
    if reply.code == "bad_token":
        return PermissionError(text)
    if reply.code == "wrong_version":
        return RuntimeError(text)
    return ValueError(text)


def act_all(clients: Sequence[PolicyClient], observations: np.ndarray, tick: int | None = None) -> np.ndarray:
    """(R,) primitives for R robots stepped by one thread: every observation is sent before any command is awaited."""
    if len(observations) != len(clients):
        raise ValueError(f"{len(observations)} observations for {len(clients)} clients")
    ticks = [client.send(obs, tick) for client, obs in zip(clients, observations, strict=True)]
    return np.array([client.receive(t) for client, t in zip(clients, ticks, strict=True)], dtype=np.int64)
