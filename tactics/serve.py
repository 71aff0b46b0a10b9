"""The policy server: robots send observations, the server runs one policy batch per decision tick and answers each.

    python -m tactics.serve --policy formation --host 127.0.0.1 --port 5580 [--mode sync|realtime]
        [--deadline-ms 50] [--sync-timeout-s 10] [--token T] [--team-size 4] [--red-policy NAME]

Transport: ZeroMQ (pyzmq) with one ROUTER socket on the server and one DEALER socket per robot (a REQ socket
works too, but would take an unasked welcome, below, for its reply). ROUTER tags every incoming message with its
connection's routing id and can answer any connection at any time, so the server collects the robots'
observations of a tick in any order and answers them together after one batched policy call; DEALER reconnects
by itself when the server goes away and comes back (a new connection, so a new routing id). Messages
are msgpack maps (`tactics.protocol`): versioned, size-capped, validated field by field; nothing is unpickled.
A bad message gets an error reply and a log line and changes nothing else.

Global state: the robots registered (hello: team, robot index, token) and the latest observation of each.
A decision tick ("round") gathers the observations of the registered robots; the policy then sees, for each
team it plays, all N rows of that team in robot order (row % N is the robot index, as `envs.scripted` needs;
a robot with nothing new this tick fills its row with its latest observation, zeros before any), and the robots
that reported get their rows' primitives.

- sync (evaluation: lock-step, deterministic): a round closes when every registered robot has sent one
  observation; the commands are those of calling the policy directly on the same rows. Rule for a robot that
  stops answering: sync_timeout_s after a round opened, the robots that have not reported are dropped from the
  lock-step set (a log line; they get not_registered, and PolicyClient says hello again by itself) and the
  round closes for the others. One whose connection is gone goes sooner (below: a robot missing from a round).
- realtime (matches): a round closes when every registered robot has sent its tick, when deadline_ms has
  passed since its first observation, or when an observation of a later tick arrives; a robot that missed it
  gets nothing and its client falls back to STAY.
- both: an observation of a tick already closed (a robot that was late, or came back) is answered at once
  with STAY (default=True); each command carries the tick the server expects next, and PolicyClient catches
  up to it. An observation more than MAX_TICKS_AHEAD past the tick the server expects is refused (tick_ahead)
  and changes nothing: one message moves the server's clock by a bounded amount only (PolicyClient then says
  hello again and takes the welcome's tick).

Who is which robot (a robot is held by one connection, its ZeroMQ routing id, at a time):
- a hello for a robot no one holds registers it; a hello from the connection that holds it is welcomed again;
  a connection that says hello as another robot leaves its old one.
- a hello for a robot that another connection holds is refused (robot_taken, and a log line) while that
  connection lives; the server checks by sending it its welcome again (at most every LIVENESS_CHECK_INTERVAL_S;
  ZeroMQ says at once whether the connection is gone, and a connection silent to ZeroMQ's heartbeat for
  HEARTBEAT_TIMEOUT_MS is closed). A robot that crashes, restarts or reconnects (DEALER's new connection has a
  new routing id) gets its robot back as soon as the old connection is gone; PolicyClient retries its hello
  until then. The robot is free at once after a bye from its holder, or a sync drop.
- a robot missing from a round open LIVENESS_CHECK_INTERVAL_S (or the realtime deadline, if shorter) has its
  connection checked the same way (rate-limited): one that is gone (a process that died without a bye) is
  unregistered with a log line, so that it costs the others a deadline for a round or two (realtime; if its host
  vanished without closing the connection, until the heartbeat closes it) or a fraction of a second (sync), not
  a deadline every tick or sync_timeout_s; one that lives but is slow stays registered and ignores the welcome
  (PolicyClient skips it).
- on a server with a token, a hello with the token takes the robot over even from a live connection (with a
  log line): every token holder is one of the team's own robots, e.g. one whose old link hangs.
- only the connection that holds a robot can send its observations or its bye (unknown_robot otherwise).
A registered robot is a participant: in sync mode a live one that goes silent holds a round for sync_timeout_s,
and in realtime one whose ticks run ahead closes rounds early, so that the others are late and get STAY. On a
loopback server without a token any local process may register a robot that no one holds: give a token where
that matters.

Binding: loopback unless told otherwise. Another address (e.g. 0.0.0.0) is refused without a shared token;
with one it is allowed, with a warning that the token travels in clear (a guard against mistakes, not against
an attacker on the network).
"""

from __future__ import annotations

import argparse
import hmac
import ipaddress
import logging
import math
import os
import signal
import sys
import threading
import time
from collections import Counter
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
import zmq

from envs.observation import ObservationLayout

from .cli import DefaultsHelpFormatter
from .protocol import (
    LIVENESS_CHECK_INTERVAL_S,
    MAX_TICKS_AHEAD,
    PRIMITIVE_VALUES,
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
    quoted,
    robot_name,
)

LOG = logging.getLogger("tactics.serve")
DEFAULT_PORT = 5580
MODES = ("sync", "realtime")
DEFAULT_DEADLINE_MS = 50.0  # realtime: a round closes this long after its first observation [ms]
DEFAULT_SYNC_TIMEOUT_S = 10.0  # sync: robots silent this long into a round are dropped from the lock step [s]
TRANSPORT_MAX_BYTES = 64 * 1024  # ZeroMQ drops a connection that sends more than this in one message
IDLE_POLL_MS = 50  # the loop looks at its stop flag at least this often [ms]
TOKEN_ENV = "NAO_SOCCER_POLICY_TOKEN"  # the token, if not given with --token (keeps it out of `ps`)
HEARTBEAT_IVL_MS = 1000  # ZeroMQ pings every connection this often [ms] (libzmq answers by itself) ...
HEARTBEAT_TIMEOUT_MS = 3000  # ... and closes one that stays silent this long, freeing its robot [ms]

RobotKey = tuple[str, int]  # (team, robot index)
_PRIMITIVES = frozenset(PRIMITIVE_VALUES)


class Policy(Protocol):
    """Anything that picks one primitive per observation row: scripted teams, learned policies."""

    def act(self, observations: np.ndarray) -> np.ndarray: ...


class PortInUseError(OSError):
    """The server's port is taken: raised by start() before anything is served."""


def policy_choices() -> list[str]:
    """The names resolve_policy knows for sure: the scripted teams (learned ones go through tactics.load_policy)."""
    from envs.scripted import SCRIPTED_TEAMS

    return list(SCRIPTED_TEAMS)


def resolve_policy(name: str) -> Policy:
    """A scripted team by name, else a learned policy through tactics.load_policy (or tactics.policy.load_policy)
    where it exists, else a ValueError naming the choices."""
    from envs import scripted

    if name in scripted.SCRIPTED_TEAMS:
        return scripted.scripted_team(name)
    load_policy = _learned_policy_loader()
    if load_policy is None:
        raise ValueError(f"unknown policy {name!r}; scripted teams: {policy_choices()} (learned policies load "
                         "through tactics.load_policy, which this version does not have yet)")
    try:
        return load_policy(name)
    except ValueError as error:  # the loader's own message names its choices
        raise ValueError(f"cannot load policy {name!r}: {error}") from error
    except (FileNotFoundError, KeyError) as error:
        raise ValueError(f"cannot load policy {name!r}: {error} (scripted teams: {policy_choices()})") from error


def _learned_policy_loader():
    """tactics.load_policy, else tactics.policy.load_policy, else None."""
    import tactics

    loader = getattr(tactics, "load_policy", None)
    if loader is None:
        try:
            from .policy import load_policy as loader
        except ImportError:
            return None
    return loader


def bind_address(host: str, port: int, token: str | None) -> str:
    """The ZeroMQ endpoint for host:port (port 0: any free port); a ValueError for an exposed host without a token."""
    if isinstance(port, bool) or not isinstance(port, int) or not 0 <= port <= 65535:
        raise ValueError(f"port must be an integer in 0..65535 (0: any free port), got {port!r}")
    host = "127.0.0.1" if host == "localhost" else host
    if not _is_loopback(host):
        if not token:
            raise ValueError(f"binding {host!r} lets other hosts reach the policy server; give a shared token "
                             f"(--token T or ${TOKEN_ENV}) or bind 127.0.0.1")
        LOG.warning("policy server bound to %s: reachable from other hosts; the token travels in clear", host)
    literal = f"[{host}]" if ":" in host else host
    return f"tcp://{literal}:{port if port else '*'}"


def _is_loopback(host: str) -> bool:
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False  # an interface name or "*": not known to be loopback


def _as_team_policies(policy: Policy | Mapping[str, Policy]) -> dict[str, Policy]:
    """{team: policy}: one policy for both teams, or a mapping for some of them; a TypeError/ValueError otherwise."""
    policies = dict(policy) if isinstance(policy, Mapping) else dict.fromkeys(TEAM_NAMES, policy)
    unknown = set(policies) - set(TEAM_NAMES)
    if unknown or not policies:
        raise ValueError(f"teams must be some of {list(TEAM_NAMES)}, got {sorted(policies)}")
    for team, p in policies.items():
        if not callable(getattr(p, "act", None)):
            raise TypeError(f"the policy for {team} must have act(observations (M, D)) -> primitives (M,); got {p!r}")
    return policies


@dataclass
class ServerStats:
    """What the server has done, for tests, benchmarks and logs."""

    rounds: int = 0  # decision ticks closed
    rounds_by_deadline: int = 0  # realtime: closed by the deadline with robots missing
    commands: int = 0  # command replies sent (defaults included)
    late: int = 0  # observations of a tick already closed, answered STAY
    policy_failures: int = 0  # policy calls that raised or returned something wrong (their robots got STAY)
    dropped: int = 0  # sync: robots dropped from the lock step for missing a round
    gone: int = 0  # robots unregistered because ZeroMQ found their connection gone (no bye)
    rejected: Counter = field(default_factory=Counter)  # error replies by code


@dataclass
class _Round:
    """One decision tick being gathered: who reported, with which tick."""

    tick: int
    opened_s: float
    reports: dict[RobotKey, int] = field(default_factory=dict)


class PolicyServer:
    """The policy server, in a thread of this process (start/stop, or a context manager) or in the foreground
    (serve_forever). See the module docstring for the modes and the rules."""

    def __init__(self, policy: Policy | Mapping[str, Policy], *, host: str = "127.0.0.1", port: int = DEFAULT_PORT,
                 mode: str = "sync", deadline_ms: float = DEFAULT_DEADLINE_MS,
                 sync_timeout_s: float = DEFAULT_SYNC_TIMEOUT_S, token: str | None = None, team_size: int = 4):
        from envs.field import check_team_size

        if mode not in MODES:
            raise ValueError(f"mode must be one of {list(MODES)}, got {mode!r}")
        if not deadline_ms > 0 or not sync_timeout_s > 0:
            raise ValueError(f"deadline_ms and sync_timeout_s must be > 0, got {deadline_ms}, {sync_timeout_s}")
        self.policies = _as_team_policies(policy)
        self.team_size = check_team_size(team_size)
        self.mode = mode
        self.token = token or None
        self.endpoint = bind_address(host, port, self.token)
        self.wait_s = deadline_ms / 1000.0 if mode == "realtime" else float(sync_timeout_s)
        self.stats = ServerStats()
        self._context: zmq.Context | None = None
        self._socket: zmq.Socket | None = None
        self._thread: threading.Thread | None = None
        self._stopping = threading.Event()
        self._reset_state()

    def _reset_state(self) -> None:
        self._registered: dict[RobotKey, list[bytes]] = {}  # robot -> the frames that address its connection
        self._robot_of: dict[bytes, RobotKey] = {}  # routing id -> robot
        self._latest: dict[RobotKey, np.ndarray] = {}  # the global state: each robot's latest observation
        self._alive_at_s: dict[RobotKey, float] = {}  # when each robot's connection was last found alive [s]
        self._round: _Round | None = None
        self._next_tick = 0

    # -- life cycle -------------------------------------------------------------------------------------------

    @property
    def port(self) -> int:
        """The bound port (the one picked when port was 0); only after start()."""
        if self._socket is None:
            raise RuntimeError("the server is not started")
        return int(self._socket.getsockopt_string(zmq.LAST_ENDPOINT).rsplit(":", 1)[1])

    def start(self) -> PolicyServer:
        """Bind (PortInUseError if taken) and serve in a background thread; returns self."""
        self.bind()
        self._thread = threading.Thread(target=self._serve, name=f"policy-server:{self.port}", daemon=True)
        self._thread.start()
        return self

    def bind(self) -> None:
        """Open and bind the ROUTER socket; a PortInUseError (nothing left open) if the address is taken."""
        if self._socket is not None:
            raise RuntimeError("the server is already started")
        self._context = zmq.Context()
        sock = self._context.socket(zmq.ROUTER)
        sock.setsockopt(zmq.LINGER, 0)
        sock.setsockopt(zmq.MAXMSGSIZE, TRANSPORT_MAX_BYTES)
        sock.setsockopt(zmq.ROUTER_MANDATORY, 1)  # a send to a gone connection raises: how a holder is checked
        sock.setsockopt(zmq.HEARTBEAT_IVL, HEARTBEAT_IVL_MS)
        sock.setsockopt(zmq.HEARTBEAT_TIMEOUT, HEARTBEAT_TIMEOUT_MS)
        sock.ipv6 = "[" in self.endpoint
        try:
            sock.bind(self.endpoint)
        except zmq.ZMQError as error:
            sock.close()
            self._context.term()
            self._context = None
            if error.errno == zmq.EADDRINUSE:
                raise PortInUseError(f"cannot serve on {self.endpoint}: the port is already in use (another policy "
                                     "server?); choose another --port, or 0 for any free one") from None
            raise OSError(f"cannot bind the policy server to {self.endpoint}: {error}") from None
        self._socket = sock
        LOG.info("policy server (%s, team size %d) on %s", self.mode, self.team_size, self.address)

    @property
    def address(self) -> str:
        """tcp://host:port as bound."""
        return self._socket.getsockopt_string(zmq.LAST_ENDPOINT) if self._socket else self.endpoint

    def stop(self, timeout_s: float = 5.0) -> None:
        """Stop serving and close the socket (idempotent)."""
        self._stopping.set()
        if self._thread is not None:
            self._thread.join(timeout_s)
            self._thread = None
        self._close()

    def _close(self) -> None:
        if self._socket is not None:
            self._socket.close(linger=0)
            self._socket = None
        if self._context is not None:
            self._context.term()
            self._context = None

    def __enter__(self) -> PolicyServer:
        return self if self._thread is not None else self.start()

    def __exit__(self, *exc) -> None:
        self.stop()

    def serve_forever(self) -> None:
        """Bind if not yet bound and serve in this thread until request_stop() (or SIGTERM / Ctrl-C in the CLI)."""
        if self._socket is None:
            self.bind()
        try:
            self._serve()
        finally:
            self._close()

    def request_stop(self) -> None:
        """Ask serve_forever (or the thread) to return within IDLE_POLL_MS; safe from a signal handler."""
        self._stopping.set()

    # -- the loop ---------------------------------------------------------------------------------------------

    def _serve(self) -> None:
        sock = self._socket
        while not self._stopping.is_set():
            try:
                if sock.poll(self._poll_timeout_ms(), zmq.POLLIN):
                    self._drain(sock)
                self._check_missing_robots()
                self._close_round_if_due()
            except Exception:  # noqa: BLE001 - log a bug and keep serving the robots
                LOG.exception("policy server: internal error; serving on")
                self._round = None

    def _poll_timeout_ms(self) -> int:
        if self._round is None:
            return IDLE_POLL_MS
        remaining_s = self._round.opened_s + self.wait_s - time.monotonic()
        return max(0, min(IDLE_POLL_MS, math.ceil(remaining_s * 1000.0)))

    def _drain(self, sock: zmq.Socket, max_messages: int = 1000) -> None:
        """Handle what has arrived, without blocking; at most max_messages so that deadlines are still checked."""
        for _ in range(max_messages):
            try:
                frames = sock.recv_multipart(zmq.NOBLOCK)
            except zmq.Again:
                return
            self._handle(frames)

    def _handle(self, frames: list[bytes]) -> None:
        """One incoming message: dispatched, or rejected with an error reply; nothing here may stop the server."""
        envelope, payload = frames[:-1], frames[-1]
        try:
            if len(frames) not in (2, 3) or (len(frames) == 3 and frames[1] != b""):
                envelope = frames[:1]
                raise ProtocolError("malformed", f"expected one frame per message, got {len(frames) - 1}")
            self._dispatch(envelope, decode(payload))
        except ProtocolError as error:
            self._reject(envelope, error)
        except Exception:  # noqa: BLE001 - a bug must not take every robot's commands down with it
            LOG.exception("policy server: internal error on a message from %s", frames[0].hex())

    def _dispatch(self, envelope: list[bytes], message: Message) -> None:
        if isinstance(message, Hello):
            self._register(envelope, message)
        elif isinstance(message, Observation):
            self._observe(envelope, message)
        elif isinstance(message, Bye):
            self._leave(envelope[0], message)
        else:
            raise ProtocolError("malformed", f"robots send hello, obs or bye, not {message.type}")

    def _reject(self, envelope: list[bytes], error: ProtocolError) -> None:
        self.stats.rejected[error.code] += 1
        LOG.warning("policy server: rejected a message from %s: %s", self._peer_name(envelope[0]), error)
        self._send(envelope, ErrorReply(error.code, error.message))

    def _peer_name(self, identity: bytes) -> str:
        key = self._robot_of.get(identity)
        return robot_name(*key) if key else f"connection {identity.hex()}"

    def _send(self, envelope: list[bytes], message: Message) -> bool:
        """Send without blocking; False (logged) if that connection is gone or its queue is full."""
        try:
            self._socket.send_multipart([*envelope, encode(message)], zmq.NOBLOCK)
            return True
        except zmq.Again:  # that robot's queue is full (it stopped reading): its loss only
            LOG.warning("policy server: %s is not reading; a %s was dropped", self._peer_name(envelope[0]),
                        message.type)
        except zmq.ZMQError as error:
            if error.errno != zmq.EHOSTUNREACH:
                raise
            self._connection_gone(envelope[0])
        return False

    def _connection_gone(self, identity: bytes) -> None:
        key = self._robot_of.get(identity)
        if key is not None:
            self.stats.gone += 1
            LOG.warning("policy server: %s's connection is gone: unregistered (it must say hello again)",
                        robot_name(*key))
            self._unregister(key)
            self._close_round_if_complete()

    # -- registration -----------------------------------------------------------------------------------------

    def _register(self, envelope: list[bytes], hello: Hello) -> None:
        """Hello: the rules are in the module docstring (who is which robot)."""
        if self.token is not None and not hmac.compare_digest((hello.token or "").encode(), self.token.encode()):
            raise ProtocolError("bad_token", "this server needs its shared token in hello")
        key = self._check_robot(hello.team, hello.robot)
        identity = envelope[0]
        holder = self._registered.get(key)
        if holder is not None and holder[0] != identity:
            self._take_over(key, holder)
        old_key = self._robot_of.get(identity)
        if old_key is not None and old_key != key:
            LOG.info("policy server: %s's connection says hello as %s", robot_name(*old_key), robot_name(*key))
            self._unregister(old_key)
        self._registered[key] = envelope
        self._robot_of[identity] = key
        self._send(envelope, self._welcome(key))

    def _take_over(self, key: RobotKey, holder: list[bytes]) -> None:
        """Free the robot for a new connection (its holder is gone, or the hello had the token), else robot_taken."""
        if self.token is not None:
            LOG.warning("policy server: %s taken over by a new connection (with the token)", robot_name(*key))
        elif self._holder_alive(key, holder):
            raise ProtocolError("robot_taken", f"{robot_name(*key)} is held by another live connection; it frees "
                                "the robot by saying bye, by closing, or by missing a sync round")
        else:
            LOG.info("policy server: %s registered again from a new connection (the old one is gone)",
                     robot_name(*key))
        self._unregister(key)

    def _holder_alive(self, key: RobotKey, holder: list[bytes]) -> bool:
        """Whether the connection holding key still lives: its welcome again, at most every
        LIVENESS_CHECK_INTERVAL_S (in between, the last answer stands)."""
        now_s = time.monotonic()
        if now_s - self._alive_at_s.get(key, -math.inf) < LIVENESS_CHECK_INTERVAL_S:
            return True
        if not self._send(holder, self._welcome(key)) and key not in self._registered:
            return False  # ZeroMQ knows that connection is gone (_send has unregistered it)
        self._alive_at_s[key] = now_s
        return True

    def _welcome(self, key: RobotKey) -> Welcome:
        return Welcome(*key, self.team_size, self.mode, self._expected_tick(), round(self.wait_s * 1000.0))

    def _check_robot(self, team: str, robot: int) -> RobotKey:
        if team not in self.policies or not 0 <= robot < self.team_size:
            raise ProtocolError("unknown_robot", f"team {quoted(team)} robot {robot} is not served here: teams "
                                f"{list(self.policies)}, robots 0..{self.team_size - 1}")
        return team, robot

    def _expected_tick(self) -> int:
        return self._round.tick if self._round is not None else self._next_tick

    def _unregister(self, key: RobotKey) -> None:
        self._alive_at_s.pop(key, None)
        envelope = self._registered.pop(key, None)
        if envelope is not None and self._robot_of.get(envelope[0]) == key:
            del self._robot_of[envelope[0]]
        if self._round is not None:
            self._round.reports.pop(key, None)

    def _leave(self, identity: bytes, bye: Bye) -> None:
        key = self._robot_of.get(identity)
        if key != (bye.team, bye.robot):
            raise ProtocolError("unknown_robot", f"this connection does not hold team {quoted(bye.team)} robot "
                                f"{bye.robot}")
        self._unregister(key)
        LOG.info("policy server: %s left", robot_name(*key))
        self._close_round_if_complete()

    # -- observations and rounds ------------------------------------------------------------------------------

    def _observe(self, envelope: list[bytes], obs: Observation) -> None:
        key = self._robot_of.get(envelope[0])
        if key is None:
            raise ProtocolError("not_registered", "say hello first (or again: this connection was dropped)")
        if key != (obs.team, obs.robot):
            raise ProtocolError("unknown_robot", f"this connection is {robot_name(*key)}, not team "
                                f"{quoted(obs.team)} robot {obs.robot}")
        check_observation(obs.values, self.team_size)
        if obs.tick - self._next_tick > MAX_TICKS_AHEAD:
            raise ProtocolError("tick_ahead", f"tick {obs.tick} is more than {MAX_TICKS_AHEAD} past the tick this "
                                f"server expects; say hello again to learn it")
        self._latest[key] = obs.values
        if obs.tick < self._next_tick:  # that tick is over
            self.stats.late += 1
            self.stats.commands += 1
            self._send(envelope, Command(*key, obs.tick, SAFE_DEFAULT, True, self._next_tick))
            return
        if self.mode == "realtime" and self._round is not None and obs.tick > self._round.tick:
            self._close_round()  # the robots have moved on: answer what this round has
        if self._round is None:
            self._round = _Round(obs.tick, time.monotonic())
        self._round.reports[key] = obs.tick
        self._close_round_if_complete()

    def _close_round_if_complete(self) -> None:
        if self._round is not None and self._round.reports and self._registered.keys() <= self._round.reports.keys():
            self._close_round()

    def _check_missing_robots(self) -> None:
        """Check the connections of the robots missing from a round open LIVENESS_CHECK_INTERVAL_S (or the realtime
        deadline, if shorter) as a hello for them would (_holder_alive, rate-limited): a robot whose process died
        without a bye is unregistered at once, not waited for at every deadline (realtime) or for sync_timeout_s
        (sync); one that is alive but slow stays registered."""
        if self._round is None or time.monotonic() < self._round.opened_s + min(self.wait_s, LIVENESS_CHECK_INTERVAL_S):
            return
        for key in [key for key in self._registered if key not in self._round.reports]:
            holder = self._registered.get(key)
            if holder is not None:
                self._holder_alive(key, holder)  # a gone one is unregistered, which may complete the round

    def _close_round_if_due(self) -> None:
        if self._round is None or time.monotonic() < self._round.opened_s + self.wait_s:
            return
        missing = [key for key in self._registered if key not in self._round.reports]
        if self.mode == "sync":
            for key in missing:
                self._unregister(key)
                self.stats.dropped += 1
                LOG.warning("policy server: %s sent nothing for %.1f s of a lock-step round: dropped (it must say "
                            "hello again)", robot_name(*key), self.wait_s)
        elif missing:
            self.stats.rounds_by_deadline += 1
            LOG.info("policy server: tick %d closed at its deadline without %s", self._round.tick,
                     [robot_name(*k) for k in missing])
        self._close_round()

    def _close_round(self) -> None:
        """Run the policy for the round's robots (one batch per policy) and send each its command."""
        current, self._round = self._round, None
        self.stats.rounds += 1
        self._next_tick = max(self._next_tick, max(current.reports.values(), default=current.tick) + 1)
        if not current.reports:
            return
        decisions = self._decide(current.reports.keys())
        for key, tick in current.reports.items():
            primitive, default = decisions[key]
            self.stats.commands += 1
            self._send(self._registered[key], Command(*key, tick, primitive, default, self._next_tick))

    def _decide(self, keys) -> dict[RobotKey, tuple[int, bool]]:
        """{robot: (primitive, is_default)} for the given robots: each policy once, on all rows of its teams."""
        teams_by_policy: dict[int, list[str]] = {}
        for team in dict.fromkeys(team for team, _ in keys):
            teams_by_policy.setdefault(id(self.policies[team]), []).append(team)
        decisions = {}
        for teams in teams_by_policy.values():
            rows = [(team, i) for team in teams for i in range(self.team_size)]
            actions = self._run_policy(self.policies[teams[0]], self._batch(rows))
            for row, key in enumerate(rows):
                decisions[key] = (SAFE_DEFAULT, True) if actions is None else (actions[row], False)
        return decisions

    def _batch(self, rows: list[RobotKey]) -> np.ndarray:
        zeros = np.zeros(ObservationLayout(self.team_size).size, dtype=np.float32)
        return np.stack([self._latest.get(key, zeros) for key in rows])

    def _run_policy(self, policy: Policy, batch: np.ndarray) -> list[int] | None:
        """The policy's primitives for the batch, or None (logged) if it raised or returned something else."""
        try:
            actions = np.asarray(policy.act(batch))
            chosen = actions.tolist() if actions.shape == (batch.shape[0],) else None
            if chosen is None or not _PRIMITIVES.issuperset(chosen):  # a set, not np.isin: 40 us less a tick
                raise ValueError(f"expected ({batch.shape[0]},) primitives in {list(PRIMITIVE_VALUES)}, "
                                 f"got {actions!r}")
            return [int(a) for a in chosen]
        except Exception:  # noqa: BLE001 - the robots get STAY, the server goes on
            self.stats.policy_failures += 1
            LOG.exception("policy server: the policy failed on a batch of %d rows; those robots get STAY",
                          batch.shape[0])
            return None


# -- command line ---------------------------------------------------------------------------------------------


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(prog="python -m tactics.serve", description=__doc__.splitlines()[0],
                                     formatter_class=DefaultsHelpFormatter)
    parser.add_argument("--policy", required=True, help=f"policy for both teams: {policy_choices()} or a learned one")
    parser.add_argument("--red-policy", help="a different policy for red (default: --policy)")
    parser.add_argument("--host", default="127.0.0.1", help="address to bind (loopback; others need --token)")
    parser.add_argument("--port", type=int, default=DEFAULT_PORT, help="TCP port (0: any free port, printed)")
    parser.add_argument("--mode", choices=MODES, default="sync", help="sync: lock-step; realtime: deadline per tick")
    parser.add_argument("--deadline-ms", type=float, default=DEFAULT_DEADLINE_MS, help="realtime tick deadline [ms]")
    parser.add_argument("--sync-timeout-s", type=float, default=DEFAULT_SYNC_TIMEOUT_S,
                        help="sync: drop robots silent this long into a round [s]")
    parser.add_argument("--token", help=f"shared token (default: ${TOKEN_ENV} if set; never shown here)")
    parser.add_argument("--team-size", type=int, default=4, help="robots per team, N (observations are 6N + 7)")
    parser.add_argument("--log-level", default="INFO", choices=["DEBUG", "INFO", "WARNING", "ERROR"],
                        help="log verbosity")
    args = parser.parse_args(argv)
    if args.token is None:
        args.token = os.environ.get(TOKEN_ENV)
    return args


def server_from_args(args: argparse.Namespace) -> PolicyServer:
    """The server the arguments describe, bound; ValueError / PortInUseError before anything is served."""
    policy = resolve_policy(args.policy)
    policies = {"blue": policy, "red": resolve_policy(args.red_policy) if args.red_policy else policy}
    server = PolicyServer(policies, host=args.host, port=args.port, mode=args.mode, deadline_ms=args.deadline_ms,
                          sync_timeout_s=args.sync_timeout_s, token=args.token, team_size=args.team_size)
    server.bind()
    return server


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    logging.basicConfig(level=args.log_level, format="%(asctime)s %(levelname)s %(message)s")
    try:
        server = server_from_args(args)
    except (ValueError, TypeError, OSError) as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    signal.signal(signal.SIGTERM, lambda *_: server.request_stop())
    print(f"serving {args.policy} ({args.mode}) on {server.address}", flush=True)
    try:
        server.serve_forever()
    except KeyboardInterrupt:
        pass
    return 0


if __name__ == "__main__":
    sys.exit(main())
