"""The policy server's wire format: versioned, validated msgpack messages between robots and the server.

Every message is one msgpack map, at most MAX_MESSAGE_BYTES long, with the schema version under "v" and its
kind under "type". Robot to server:

| type | fields |
|---|---|
| hello | team ("blue" / "red"), robot (index 0..N-1), token (str or nil, optional) |
| obs | team, robot, tick (int, 0 .. TICK_LIMIT - 1), dtype ("f4" / "f8": little-endian float32 / 64), obs (bin) |
| bye | team, robot: the robot leaves; the server stops waiting for it |

Server to robot:

| type | fields |
|---|---|
| welcome | team, robot, team_size, mode ("sync" / "realtime"), tick (next expected), wait_ms (limit per tick) |
| cmd | team, robot, tick (the observation's), primitive (0..5, `envs.actions`), default (bool), next_tick (int) |
| error | code (one of ERROR_CODES), message (str, for people) |

| error code | why |
|---|---|
| malformed | not one msgpack map of plain types, a missing or wrongly typed field, an unknown type |
| oversized | longer than MAX_MESSAGE_BYTES |
| wrong_version | "v" is not SCHEMA_VERSION |
| bad_token | a hello without the server's token |
| unknown_robot | a team or robot index this server does not serve, or not this connection's robot |
| robot_taken | a hello for a robot that another live connection holds (`tactics.serve` states the rule) |
| not_registered | an observation from a connection that has not said hello (or was dropped): say hello again |
| bad_observation | wrong length or dtype, or a value that is not finite |
| tick_ahead | an observation's tick is over MAX_TICKS_AHEAD past the tick the server expects: hello again says which |

A command's default is True when its primitive is the safe default STAY rather than the policy's choice (a
late observation, a policy that failed); next_tick is the tick the server expects next, so that a robot that
fell behind catches up. The server may send a registered robot its welcome again unasked, to check that its
connection still lives when another connection asks for that robot: a robot ignores a welcome it did not wait
for. Decoding (the `msgpack` C extension) builds nothing but msgpack's plain types: no ext types (timestamps
included), no pickle, map keys str or bytes only, strings valid UTF-8, exactly one object per message, at most
MAX_ENTRIES per map or array and nesting within msgpack's depth limit; the observation is read with
numpy.frombuffer from a bin of the exact length (6N + 7 floats). Every check that fails raises ProtocolError
with a code from ERROR_CODES, which the server sends back as an error reply.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import msgpack
import numpy as np

from envs.actions import Action
from envs.observation import ObservationLayout

SCHEMA_VERSION = 1
MAX_MESSAGE_BYTES = 4096  # larger messages are refused unread (an 11-a-side float64 observation is 600 bytes)
TEAM_NAMES = ("blue", "red")  # = envs.pettingzoo_env.TEAM_NAMES (tested), not imported: that import takes 1.5 s
OBSERVATION_DTYPES = {"f4": np.dtype("<f4"), "f8": np.dtype("<f8")}  # on the wire
_NATIVE_DTYPES = {"f4": np.float32, "f8": np.float64}  # once decoded
PRIMITIVE_VALUES = tuple(int(a) for a in Action)
SAFE_DEFAULT = int(Action.STAY)
ERROR_CODES = ("malformed", "oversized", "wrong_version", "bad_token", "unknown_robot", "robot_taken",
               "not_registered", "bad_observation", "tick_ahead")  # the module docstring says what each means
TICK_LIMIT = 2**62  # ticks are 0 .. TICK_LIMIT - 1: far more than any match, and within every msgpack int
# An observation's tick may run this far past the tick the server expects (10 s of 0.2 s decision ticks,
# envs.tactical.DECISION_TICK_S): a robot whose own loop skipped ticks is still served, and no one message
# moves the server's clock further (a tick near TICK_LIMIT once pushed it past the schema: every reply was
# unreadable). A robot further ahead gets tick_ahead and says hello again to learn the tick.
MAX_TICKS_AHEAD = 50
# The server checks whether the connection holding a robot still lives at most this often [s], when another
# connection asks for that robot or when the robot is missing from a round: a flood of such hellos costs the
# holder a few welcomes a second, no more, and a robot that died without a bye is found within a round or two.
LIVENESS_CHECK_INTERVAL_S = 0.2
MAX_ENTRIES = 32  # entries in one msgpack map or array (the largest message has 8 fields)
MAX_ERROR_TEXT = 300  # characters of an error reply's message (it may quote what the robot sent)
_UNPACK_OPTIONS = {
    "raw": False, "unicode_errors": "strict", "strict_map_key": True, "use_list": True, "timestamp": 0,
    "max_str_len": MAX_MESSAGE_BYTES, "max_bin_len": MAX_MESSAGE_BYTES, "max_array_len": MAX_ENTRIES,
    "max_map_len": MAX_ENTRIES, "max_ext_len": 0,  # ext types (timestamps too) are refused, of any length
}

class ProtocolError(ValueError):
    """A message that breaks the schema; code is one of ERROR_CODES, message at most MAX_ERROR_TEXT characters."""

    def __init__(self, code: str, message: str):
        assert code in ERROR_CODES, code
        message = message if len(message) <= MAX_ERROR_TEXT else message[:MAX_ERROR_TEXT - 3] + "..."
        super().__init__(f"{code}: {message}")
        self.code = code
        self.message = message


def quoted(value, limit: int = 40) -> str:
    """repr(value), cut to about limit characters: for error messages and logs that quote what a robot sent."""
    text = repr(value)
    return text if len(text) <= limit else text[:limit] + "..."


@dataclass(frozen=True)
class Hello:
    team: str
    robot: int
    token: str | None = None
    type = "hello"

    def fields(self) -> dict:
        return {"team": self.team, "robot": self.robot, "token": self.token}


@dataclass(frozen=True)
class Observation:
    team: str
    robot: int
    tick: int
    values: np.ndarray = field(repr=False)  # (6N + 7,) float32 or float64
    type = "obs"

    def fields(self) -> dict:
        dtype = "f4" if self.values.dtype == np.float32 else "f8"
        data = np.asarray(self.values, dtype=OBSERVATION_DTYPES[dtype]).tobytes()
        return {"team": self.team, "robot": self.robot, "tick": self.tick, "dtype": dtype, "obs": data}


@dataclass(frozen=True)
class Bye:
    team: str
    robot: int
    type = "bye"

    def fields(self) -> dict:
        return {"team": self.team, "robot": self.robot}


@dataclass(frozen=True)
class Welcome:
    team: str
    robot: int
    team_size: int
    mode: str
    tick: int
    wait_ms: int  # the deadline (realtime) or the lock-step timeout (sync) of a tick [ms]
    type = "welcome"

    def fields(self) -> dict:
        return {"team": self.team, "robot": self.robot, "team_size": self.team_size, "mode": self.mode,
                "tick": self.tick, "wait_ms": self.wait_ms}


@dataclass(frozen=True)
class Command:
    team: str
    robot: int
    tick: int
    primitive: int
    default: bool = False
    next_tick: int = 0
    type = "cmd"

    def fields(self) -> dict:
        return {"team": self.team, "robot": self.robot, "tick": self.tick, "primitive": self.primitive,
                "default": self.default, "next_tick": self.next_tick}


@dataclass(frozen=True)
class ErrorReply:
    code: str
    message: str
    type = "error"

    def fields(self) -> dict:
        return {"code": self.code, "message": self.message}


Message = Hello | Observation | Bye | Welcome | Command | ErrorReply


def encode(message: Message) -> bytes:
    """The message as one msgpack map with the schema version and its type."""
    return msgpack.packb({"v": SCHEMA_VERSION, "type": message.type, **message.fields()}, use_bin_type=True)


def decode(data: bytes) -> Message:
    """One message from the wire, fully checked, or a ProtocolError saying what is wrong."""
    if not isinstance(data, bytes | bytearray | memoryview):
        raise ProtocolError("malformed", f"expected bytes, got {type(data).__name__}")
    if len(data) > MAX_MESSAGE_BYTES:
        raise ProtocolError("oversized", f"{len(data)} bytes; at most {MAX_MESSAGE_BYTES}")
    raw = _unpack(data)
    if not isinstance(raw, dict):
        raise ProtocolError("malformed", f"expected a msgpack map, got {type(raw).__name__}")
    version = raw.get("v")
    if version != SCHEMA_VERSION or isinstance(version, bool):
        raise ProtocolError("wrong_version", f"schema version {quoted(version)}; this server speaks {SCHEMA_VERSION}")
    kind = raw.get("type")
    parse = _PARSERS.get(kind) if isinstance(kind, str) else None
    if parse is None:
        raise ProtocolError("malformed", f"unknown message type {quoted(kind)}; allowed: {list(_PARSERS)}")
    return parse(raw)


def _ext_refused(code: int, data: bytes):
    raise ValueError(f"ext type {code}")


def _unpack(data: bytes):
    """Exactly one msgpack object of plain types, within _UNPACK_OPTIONS' limits, or a ProtocolError."""
    try:
        return msgpack.unpackb(data, ext_hook=_ext_refused, **_UNPACK_OPTIONS)
    except msgpack.ExtraData as extra:
        raise ProtocolError("malformed", f"{len(extra.extra)} bytes after the message") from None
    except Exception as error:  # noqa: BLE001 - any decoding failure (incl. deep nesting) is a malformed message
        raise ProtocolError("malformed", f"not msgpack ({type(error).__name__}: {quoted(str(error), 80)})") from None


def _get(raw: dict, name: str, kinds: type | tuple[type, ...]):
    """raw[name] if present and of one of the kinds (bool is never an int), else a ProtocolError."""
    if name not in raw:
        raise ProtocolError("malformed", f"{raw.get('type')} needs field {name!r}")
    value = raw[name]
    if isinstance(value, bool) and bool not in (kinds if isinstance(kinds, tuple) else (kinds,)):
        raise ProtocolError("malformed", f"field {name!r} must be {_kind_names(kinds)}, got a bool")
    if not isinstance(value, kinds):
        raise ProtocolError("malformed", f"field {name!r} must be {_kind_names(kinds)}, got {type(value).__name__}")
    return value


def _kind_names(kinds) -> str:
    return " or ".join(k.__name__ for k in (kinds if isinstance(kinds, tuple) else (kinds,)))


def _robot(raw: dict) -> tuple[str, int]:
    team = _get(raw, "team", str)
    robot = _get(raw, "robot", int)
    if robot < 0 or robot > 10_000:
        raise ProtocolError("malformed", f"robot index {robot} out of range")
    return team, robot


def _tick(raw: dict, name: str = "tick") -> int:
    tick = _get(raw, name, int)
    if not 0 <= tick < TICK_LIMIT:
        raise ProtocolError("malformed", f"{name} {tick} must be in 0 .. TICK_LIMIT - 1 = {TICK_LIMIT - 1}")
    return tick


def _parse_hello(raw: dict) -> Hello:
    token = raw.get("token")
    if token is not None and not isinstance(token, str):
        raise ProtocolError("malformed", f"field 'token' must be str or nil, got {type(token).__name__}")
    return Hello(*_robot(raw), token=token)


def _parse_observation(raw: dict) -> Observation:
    team, robot = _robot(raw)
    tick = _tick(raw)
    dtype = _get(raw, "dtype", str)
    if dtype not in OBSERVATION_DTYPES:
        raise ProtocolError("bad_observation", f"dtype {quoted(dtype)}; allowed: {list(OBSERVATION_DTYPES)}")
    data = _get(raw, "obs", bytes)
    if len(data) % OBSERVATION_DTYPES[dtype].itemsize:
        raise ProtocolError("bad_observation", f"{len(data)} bytes is not a whole number of {dtype} values")
    values = np.frombuffer(data, dtype=OBSERVATION_DTYPES[dtype]).astype(_NATIVE_DTYPES[dtype])
    if not np.isfinite(values).all():
        raise ProtocolError("bad_observation", "observation has values that are not finite (nan or inf)")
    return Observation(team, robot, tick, values)


def _parse_bye(raw: dict) -> Bye:
    return Bye(*_robot(raw))


def _parse_welcome(raw: dict) -> Welcome:
    team, robot = _robot(raw)
    return Welcome(team, robot, _get(raw, "team_size", int), _get(raw, "mode", str), _tick(raw),
                   _get(raw, "wait_ms", int))


def _parse_command(raw: dict) -> Command:
    team, robot = _robot(raw)
    primitive = _get(raw, "primitive", int)
    if primitive not in PRIMITIVE_VALUES:
        raise ProtocolError("malformed", f"primitive {primitive} not in {list(PRIMITIVE_VALUES)}")
    return Command(team, robot, _tick(raw), primitive, _get(raw, "default", bool), _tick(raw, "next_tick"))


def _parse_error(raw: dict) -> ErrorReply:
    code = _get(raw, "code", str)
    if code not in ERROR_CODES:
        raise ProtocolError("malformed", f"unknown error code {quoted(code)}")
    return ErrorReply(code, _get(raw, "message", str))


_PARSERS = {"hello": _parse_hello, "obs": _parse_observation, "bye": _parse_bye, "welcome": _parse_welcome,
            "cmd": _parse_command, "error": _parse_error}


def check_observation(values: np.ndarray, team_size: int) -> None:
    """A ProtocolError unless values is a flat vector of 6N + 7 finite floats."""
    expected = ObservationLayout(team_size).size
    if values.ndim != 1 or values.shape[0] != expected:
        raise ProtocolError("bad_observation", f"observation of shape {values.shape}; expected ({expected},) "
                            f"= 6N + 7 for team size {team_size}")


def robot_name(team: str, robot: int) -> str:
    """blue_0 .. red_{N-1}, as envs.pettingzoo_env.agent_names."""
    return f"{team}_{robot}"

