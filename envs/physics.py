"""PhysicsWorld: one match in MuJoCo, 2N NAOs under their whole-body controllers, a ball, goals that stop it.

The same `World` interface as the TacticalWorld (see `envs.world`): the match loop, referee, observations,
rewards and statistics do not know which world they drive. A decision tick (0.2 s) is 20 control ticks of
the body (10 ms each). Each robot's action (`envs.actions`) becomes a `nao_wbc` command; SHOOT and PASS become
the walk-up KICK with the ball's position, the target and the strength in the robot's frame, sent afresh every
tick while the robot walks up, committed whatever it is told next (the body picks the foot, and gives up if the
ball moves away). Falls happen in contact and are the body's: detected, counted, got up from or served by the
referee's placement (`nao_wbc.squad`), while the match goes on.
The world draws from its seed where real matches vary (`envs.variation`): kick-off placement, sensor noise,
servo gains, the ball; so two seeds play two matches.
"""

from __future__ import annotations

import dataclasses
import math

import mujoco
import numpy as np

from nao_wbc.approach import ApproachSettings
from nao_wbc.body import NoisySensors
from nao_wbc.controller import CONTROL_DT_S
from nao_wbc.kick import IN_WALK_ROLL_OUT, WALK_UP_ROLL_OUT
from nao_wbc.mujoco_model import BALL_RADIUS_M, FLOOR_BIT, floor_scene, robot_prefix
from nao_wbc.primitives import MIN_KICK_DISTANCE_M, Command, Primitive
from nao_wbc.squad import Squad

from .actions import KICK_ACTIONS, Action, KickRule, kick_targets, within_kick_cone
from .calibration import load_calibration
from .field import Field, check_team_size, field_for_team_size
from .possession import NO_ROBOT, uncontested_robot
from .seeding import PHYSICS_STREAM, match_rngs
from .tactical import DECISION_TICK_S
from .variation import PhysicsVariation
from .world import WorldEvents

STRONGEST_KICK_M = WALK_UP_ROLL_OUT[0][0]  # the body's strongest walk-up kick rolls the ball this far [m]
# The softest kick the body makes from the walk [m]: a softer pass stops and kicks standing, 1-1.7 s later to the
# ball (envs.calibrate), so PASS asks for at least this.
SOFTEST_WALK_KICK_M = min(roll_out for roll_out, _ in IN_WALK_ROLL_OUT)
WALK_UP_REACH_M = ApproachSettings().reach_m  # the body walks up to a ball no farther than this [m]
AIM_FROM_BALL_M = 10 * MIN_KICK_DISTANCE_M  # a KICK's target lies at least this far from the ball (`_away_from_ball`)
SEEDED = PhysicsVariation()  # the variation a physics match draws from its seed unless told otherwise

TEAM_RGBA = ((0.15, 0.35, 0.9, 1.0), (0.9, 0.2, 0.15, 1.0))  # team 0 blue, team 1 red (the paper's snapshots)
GRASS_RGBA = (0.2, 0.55, 0.25, 1.0)
LINE_RGBA = (1.0, 1.0, 1.0, 1.0)
GOAL_RGBA = (0.95, 0.95, 0.95, 1.0)
LINE_WIDTH_M = 0.05  # SPL lines [m]
LINE_HEIGHT_M = 0.001  # painted: visual only, no collision [m]
POST_RADIUS_M = 0.05  # SPL goal posts are 0.1 m across [m]
GOAL_HEIGHT_M = 0.8  # crossbar's lower edge [m] (SPL)
NET_THICKNESS_M = 0.02  # the goal's back and side walls [m]
BOARD_HEIGHT_M = 0.1  # boards around the carpet keep the ball in the world [m]


def _box(body: mujoco.MjsBody, name: str, centre, half_size, rgba, solid: bool) -> None:
    g = body.add_geom(name=name, type=mujoco.mjtGeom.mjGEOM_BOX, pos=np.asarray(centre, float),
                      size=np.asarray(half_size, float), rgba=np.asarray(rgba, float))
    g.contype, g.conaffinity = (FLOOR_BIT, FLOOR_BIT) if solid else (0, 0)


def _add_lines(world: mujoco.MjsBody, f: Field) -> None:
    """Touch and goal lines, halfway line, penalty areas, and the centre circle as short segments."""
    w, z = LINE_WIDTH_M, LINE_HEIGHT_M / 2
    hx, hy = f.half_length_m, f.half_width_m
    px, pw = f.penalty_area_length_m, f.penalty_area_width_m
    # (centre x, centre y, length along x, length along y) [m]
    segments = [(0, hy, 2 * hx + w, w), (0, -hy, 2 * hx + w, w), (hx, 0, w, 2 * hy), (-hx, 0, w, 2 * hy),
                (0, 0, w, 2 * hy)]
    for side in (1, -1):
        segments += [(side * (hx - px), 0, w, pw + w), (side * (hx - px / 2), pw / 2, px, w),
                     (side * (hx - px / 2), -pw / 2, px, w)]
    for k, (x, y, lx, ly) in enumerate(segments):
        _box(world, f"line{k}", (x, y, z), (lx / 2, ly / 2, z), LINE_RGBA, solid=False)
    n, r = 32, f.centre_circle_radius_m
    chord = 2 * r * math.sin(math.pi / n)
    for k in range(n):
        a = 2 * math.pi * (k + 0.5) / n
        g = world.add_geom(name=f"circle{k}", type=mujoco.mjtGeom.mjGEOM_BOX,
                           pos=np.array([r * math.cos(a), r * math.sin(a), z]),
                           size=np.array([w / 2, chord / 2 + 0.01, z]), rgba=np.asarray(LINE_RGBA),
                           quat=np.array([math.cos(a / 2), 0, 0, math.sin(a / 2)]))
        g.contype = g.conaffinity = 0


def _add_goal(body: mujoco.MjsBody, f: Field, side: int) -> None:
    """Posts and crossbar on the goal line, back and side walls (the net) that stop the ball, as geoms of `body`
    (a static body; its name prefixes theirs)."""
    x = side * f.half_length_m
    gy = f.goal_half_width_m + POST_RADIUS_M
    name = body.name
    for k, y in enumerate((gy, -gy)):
        g = body.add_geom(name=f"{name}_post{k}", type=mujoco.mjtGeom.mjGEOM_CYLINDER,
                           pos=np.array([x + side * POST_RADIUS_M, y, GOAL_HEIGHT_M / 2]),
                           size=np.array([POST_RADIUS_M, GOAL_HEIGHT_M / 2, 0]), rgba=np.asarray(GOAL_RGBA))
        g.contype, g.conaffinity = FLOOR_BIT, FLOOR_BIT
    d, t = f.goal_depth_m, NET_THICKNESS_M / 2
    h = GOAL_HEIGHT_M / 2
    _box(body, f"{name}_bar", (x + side * POST_RADIUS_M, 0, GOAL_HEIGHT_M + POST_RADIUS_M),
         (POST_RADIUS_M, gy + POST_RADIUS_M, POST_RADIUS_M), GOAL_RGBA, solid=True)
    net = (0.85, 0.85, 0.85, 0.35)
    _box(body, f"{name}_back", (x + side * (d + t), 0, h), (t, gy, h), net, solid=True)
    for k, y in enumerate((gy, -gy)):
        _box(body, f"{name}_side{k}", (x + side * d / 2, y, h), (d / 2, t, h), net, solid=True)


def _add_boards(body: mujoco.MjsBody, f: Field) -> None:
    """Low boards at the carpet's edge: a ball the referee has not yet put back cannot roll away forever."""
    hx, hy = f.half_length_m + f.border_strip_m, f.half_width_m + f.border_strip_m
    t, h = NET_THICKNESS_M / 2, BOARD_HEIGHT_M / 2
    rgba = (0.3, 0.3, 0.3, 1.0)
    _box(body, "board_px", (hx + t, 0, h), (t, hy, h), rgba, solid=True)
    _box(body, "board_nx", (-hx - t, 0, h), (t, hy, h), rgba, solid=True)
    _box(body, "board_py", (0, hy + t, h), (hx, t, h), rgba, solid=True)
    _box(body, "board_ny", (0, -hy - t, h), (hx, t, h), rgba, solid=True)


def pitch_scene(team_size: int, field: Field | None = None) -> mujoco.MjSpec:
    """The MuJoCo spec of a match: the body's floor with 2N NAOs and one ball, plus lines, goals, boards;
    robots 0..N-1 coloured blue, N..2N-1 red."""
    team_size = check_team_size(team_size)
    f = field or field_for_team_size(team_size)
    spec = floor_scene(2 * team_size, spacing_m=0.5, balls=1)
    spec.modelname = "nao_soccer_pitch"
    spec.geom("floor").rgba = np.asarray(GRASS_RGBA)
    world = spec.worldbody
    _add_lines(world, f)
    # The goals and boards are static bodies of their own: on the world body, beside the floor's endless plane,
    # MuJoCo's midphase tested every robot limb against their boxes every step (a tenth of the physics step).
    for side in (1, -1):
        _add_goal(world.add_body(name="goal_pos" if side > 0 else "goal_neg"), f, side)
    _add_boards(world.add_body(name="boards"), f)
    for i in range(2 * team_size):
        rgba = np.asarray(TEAM_RGBA[0 if i < team_size else 1])
        for g in spec.geoms:
            if g.name.startswith(robot_prefix(i)):
                g.rgba = rgba
    return spec


class PhysicsWorld:
    """One match (B = 1) of 2N whole-body-controlled NAOs in MuJoCo; see the module docstring."""

    def __init__(self, num_matches: int = 1, team_size: int = 4, field: Field | None = None, seed: int | None = 0,
                 tick_s: float = DECISION_TICK_S, variation: PhysicsVariation | None = SEEDED):
        if num_matches != 1:
            raise ValueError(f"the physics world runs one match at a time (num_matches must be 1, got {num_matches})")
        self.num_matches = 1
        self.team_size = check_team_size(team_size)
        self.field = field or field_for_team_size(self.team_size)
        self.tick_s = float(tick_s)
        self.ball_radius_m = BALL_RADIUS_M
        self.control_ticks = round(self.tick_s / CONTROL_DT_S)
        if not math.isclose(self.control_ticks * CONTROL_DT_S, self.tick_s):
            raise ValueError(f"tick_s must be a whole number of {CONTROL_DT_S} s control ticks, got {tick_s}")
        r = 2 * self.team_size
        self.squad = Squad(r, balls=1, scene=pitch_scene(self.team_size, self.field))
        self.model, self.data = self.squad.model, self.squad.data
        self._ball_geom = self.model.geom("ball0").id
        self._robot_of_geom = np.full(self.model.ngeom, NO_ROBOT)
        for i, nao in enumerate(self.squad.robots):
            self._robot_of_geom[list(nao.geom_ids)] = i
        self._commands: list[Action | None] = [None] * r
        self._kick_kinds: list[Action | None] = [None] * r  # each robot's last SHOOT or PASS: the kick it makes
        self._kick_met = [-1] * r  # each robot's last kick (its controller's count) that has met the ball
        self.control_tick_listeners: list = []  # called with (data, time_s) after every 10 ms tick (recording)
        self.variation = variation  # None: exact placements, true sensors, every robot and ball as built
        # the targets rule's kicks are the body's own; its ball and robot speeds the calibrated ones
        self.kick_rule = dataclasses.replace(KickRule.from_calibration(load_calibration()),
                                             strongest_m=STRONGEST_KICK_M, softest_pass_m=SOFTEST_WALK_KICK_M)
        ball = self._ball_body = self.model.body("ball0").id
        self._as_built = {"servo_gain": self.model.actuator_gainprm[:, 0].copy(),
                          "servo_bias": self.model.actuator_biasprm[:, 1:3].copy(),
                          "ball_mass": float(self.model.body_mass[ball]),
                          "ball_inertia": self.model.body_inertia[ball].copy(),
                          "ball_friction": self.model.geom_friction[self._ball_geom].copy()}
        self.seed(seed)

    # --- the World interface ---
    @property
    def robot_xy_m(self) -> np.ndarray:
        return np.array([[n.position_xy() for n in self.squad.robots]])

    @property
    def robot_heading_rad(self) -> np.ndarray:
        return np.array([[n.yaw_rad() for n in self.squad.robots]])

    @property
    def robot_busy(self) -> np.ndarray:
        return np.array([[c.busy or c.walking_up for c in self.squad.controllers]])

    @property
    def robot_fallen(self) -> np.ndarray:
        return np.array([[r.down for r in self.squad.records]])

    @property
    def ball_xy_m(self) -> np.ndarray:
        return self.squad.ball_xy(0)[None, :]

    @property
    def ball_velocity_mps(self) -> np.ndarray:
        v = self.squad.ball_dof[0]
        return self.data.qvel[v:v + 2][None, :].copy()

    @property
    def time_s(self) -> float:
        return self.squad.time_s

    def seed(self, seed: int | None, first_match: int = 0) -> None:
        """The match's own stream (`envs.seeding`, PHYSICS_STREAM), split into one for the kick-offs, one for the
        ball and one per robot, so that what one draws does not shift another's draws; the variation is drawn
        here, for the whole match (`envs.variation`)."""
        root = match_rngs(seed, 1, PHYSICS_STREAM, first_match)[0]
        self.rng, ball_rng, *robot_rngs = root.spawn(2 + len(self.squad.robots))
        self._vary_robots(robot_rngs)
        self._vary_ball(ball_rng)

    def _vary_robots(self, robot_rngs: list[np.random.Generator]) -> None:
        """Each robot's sensor errors and servo gains, from the gains as built."""
        v, m, built = self.variation, self.model, self._as_built
        m.actuator_gainprm[:, 0] = built["servo_gain"]
        m.actuator_biasprm[:, 1:3] = built["servo_bias"]
        for nao, rng in zip(self.squad.robots, robot_rngs, strict=True):
            nao.sensors = None if v is None else NoisySensors(v.sensors, rng)
            if v is None:
                continue
            scale = rng.uniform(1.0 - v.servo_gain_spread, 1.0 + v.servo_gain_spread, len(nao.actuators))
            m.actuator_gainprm[nao.actuators, 0] *= scale
            m.actuator_biasprm[nao.actuators, 1:3] *= scale[:, None]

    def _vary_ball(self, rng: np.random.Generator) -> None:
        v, m, built, ball = self.variation, self.model, self._as_built, self._ball_body
        mass, rolling = (1.0, 1.0) if v is None else (
            rng.uniform(1.0 - v.ball_mass_spread, 1.0 + v.ball_mass_spread),
            rng.uniform(1.0 - v.ball_rolling_friction_spread, 1.0 + v.ball_rolling_friction_spread))
        m.body_mass[ball] = built["ball_mass"] * mass
        m.body_inertia[ball] = built["ball_inertia"] * mass
        m.geom_friction[self._ball_geom] = built["ball_friction"] * np.array([1.0, 1.0, rolling])

    def kick_off_spots(self, xy_m: np.ndarray, heading_rad: np.ndarray,
                       mask: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Where robots sent to (B, R, 2) [m] facing (B, R) [rad] stand for a kick-off: each within the
        variation's jitter of its spot and heading, drawn from the seed (exactly there without variation).
        mask is the World's (B,) one; a physics world holds a single match, which is masked whenever this is
        called, so it needs no reading."""
        xy = np.array(xy_m, dtype=float)
        heading = np.array(heading_rad, dtype=float)
        v = self.variation
        if v is not None:
            xy += self.rng.uniform(-v.kick_off_jitter_m, v.kick_off_jitter_m, xy.shape)
            heading += self.rng.uniform(-v.kick_off_jitter_rad, v.kick_off_jitter_rad, heading.shape)
        return xy, heading

    def place_robots(self, mask: np.ndarray, xy_m: np.ndarray, heading_rad: np.ndarray) -> None:
        if not np.asarray(mask, dtype=bool).reshape(-1)[0]:
            return
        xy = np.broadcast_to(xy_m, (1, 2 * self.team_size, 2))[0]
        heading = np.broadcast_to(heading_rad, (1, 2 * self.team_size))[0]
        for i in range(2 * self.team_size):
            self.squad.stand_robot(i, float(xy[i, 0]), float(xy[i, 1]), float(heading[i]))
        self._commands = [None] * (2 * self.team_size)
        self._kick_kinds = [None] * (2 * self.team_size)

    def place_ball(self, mask: np.ndarray, xy_m: np.ndarray) -> None:
        if not np.asarray(mask, dtype=bool).reshape(-1)[0]:
            return
        x, y = np.broadcast_to(xy_m, (1, 2))[0]
        self.squad.place_ball(0, float(x), float(y))
        mujoco.mj_forward(self.model, self.data)

    # --- one decision tick ---
    def step(self, actions: np.ndarray) -> WorldEvents:
        """Command every standing, idle robot, then run the body for one decision tick."""
        a = np.asarray(actions).reshape(-1)
        for i, action in enumerate(a):
            self._command(i, Action(int(action)))
        falls_before = [r.falls for r in self.squad.records]
        kicker = toucher = NO_ROBOT
        launched = False
        for _ in range(self.control_ticks):
            self.squad.tick()
            for listener in self.control_tick_listeners:
                listener(self.data, self.squad.time_s)
            depth = self.ball_contact_depths()
            touching = np.isfinite(depth)
            if not touching.any():  # most control ticks: nobody at the ball
                continue
            kicking = touching & self._kicking_afresh()
            launched |= bool(kicking.any())
            touched = int(uncontested_robot(depth[None], self.team_size)[0])
            if touched != NO_ROBOT:
                toucher = touched
                if kicking[touched]:
                    kicker = touched
            for i in np.flatnonzero(kicking):
                self._kick_met[i] = self.squad.controllers[i].stats.kicks
        fell = np.array([[r.falls > f for r, f in zip(self.squad.records, falls_before, strict=True)]])
        # not self._commands: that is None from the tick the robot commits to its kick until the kick ends
        passing = kicker != NO_ROBOT and self._kick_kinds[kicker] is Action.PASS
        return WorldEvents(kicker=np.array([kicker]), toucher=np.array([toucher]), fell=fell,
                           launched=np.array([launched]), passing=np.array([passing]))

    def _kicking_afresh(self) -> np.ndarray:
        """(R,) bool: robots in a kick's swing that has not met the ball yet. One kick is one launch, as in the
        tactical world: a swing's foot often stays on the ball across a decision tick, or meets it again, and each
        tick it did was reported as a kick (a shot counted twice)."""
        return np.array([c.kicking and c.stats.kicks != met
                         for c, met in zip(self.squad.controllers, self._kick_met, strict=True)])

    def _command(self, i: int, action: Action) -> None:
        ctrl = self.squad.controllers[i]
        if self.squad.records[i].down or ctrl.busy:
            self._commands[i] = None  # a fallen or kicking robot takes its next command afresh
            return
        if ctrl.walking_up and self._kick_kinds[i] is not None:
            # a walk-up is committed (`envs.actions`): it goes on, whatever it is told; also one the body took up
            # again after a stop off the line (its command was dropped at the commit)
            action = self._kick_kinds[i]
        if int(action) in KICK_ACTIONS:
            kick = self._walk_up_kick(i, action)
            if kick is not None:
                ctrl.set_command(kick)  # every tick: the body re-sights the ball and the target
                self._commands[i] = self._kick_kinds[i] = action
                return
            action = Action.STAY  # out of reach: the robot stands, as in the tactical world
        if action != self._commands[i]:
            ctrl.set_command(Command(Primitive[action.name]))
        self._commands[i] = action

    def _walk_up_kick(self, i: int, action: Action) -> Command | None:
        """The body's KICK for robot i's SHOOT or PASS (targets by `envs.actions`' rule), or None when the ball
        is out of reach."""
        nao = self.squad.robots[i]
        ball = self.squad.ball_xy(0)
        if math.dist(ball, nao.position_xy()) > WALK_UP_REACH_M:
            return None
        target, strength = kick_targets(self.robot_xy_m, np.array([i]), ball[None, :], self.field, self.kick_rule,
                                        np.array([action is Action.PASS]))
        yaw = nao.yaw_rad()
        facing = np.array([math.cos(yaw), math.sin(yaw)])
        target = _away_from_ball(ball, within_kick_cone(ball[None, :], target, facing[None, :])[0], facing)
        asked = float(strength[0])
        strength = asked if asked < STRONGEST_KICK_M else None  # None: the strongest kick
        return Command(Primitive.KICK, ball_xy_m=self._in_robot_frame(i, ball), target_xy_m=self._in_robot_frame(
            i, target), strength_m=strength)

    def _in_robot_frame(self, i: int, xy_m: np.ndarray) -> tuple[float, float]:
        nao = self.squad.robots[i]
        rel = xy_m - nao.position_xy()
        c, s = math.cos(nao.yaw_rad()), math.sin(nao.yaw_rad())
        return float(c * rel[0] + s * rel[1]), float(-s * rel[0] + c * rel[1])

    def ball_contact_depths(self) -> np.ndarray:
        """(R,) how deep each robot presses into the ball now [m] (inf: not touching it)."""
        c = self.data.contact  # arrays over this step's contacts
        return ball_contact_depths(c.geom1, c.geom2, c.dist, self._ball_geom, self._robot_of_geom, 2 * self.team_size)


def _away_from_ball(ball_xy: np.ndarray, target_xy: np.ndarray, facing: np.ndarray) -> np.ndarray:
    """The target moved out along its line to at least AIM_FROM_BALL_M from the ball: a ball that lies on
    its aim point (a shot at the goal line's aim point from 4 cm, say) still has a direction for the body's
    KICK, which refuses a target on the ball; the direction is all a kick takes from it (SHOOT kicks at full
    strength). A target exactly on the ball takes the facing, as the tactical world does."""
    line = target_xy - ball_xy
    length = math.hypot(*line)
    if length >= AIM_FROM_BALL_M:
        return target_xy
    u = line / length if length > 1e-9 else facing
    return ball_xy + AIM_FROM_BALL_M * u


def ball_contact_depths(geom1: np.ndarray, geom2: np.ndarray, dist_m: np.ndarray, ball_geom: int,
                        robot_of_geom: np.ndarray, robots: int) -> np.ndarray:
    """(R,) the deepest contact of each robot with the ball [m] (MuJoCo's dist, < 0 in penetration; inf: none),
    from a step's contact arrays and the robot each geom belongs to (NO_ROBOT for the world's geoms).

    The toucher is then the deepest (`envs.possession.uncontested_robot`), not the first contact listed: MuJoCo
    lists contacts in body order, which would favour the lower index.
    """
    other = np.where(geom1 == ball_geom, geom2, np.where(geom2 == ball_geom, geom1, -1))
    touching = other >= 0
    robot = robot_of_geom[other[touching]]
    on_robot = robot != NO_ROBOT
    depth = np.full(robots, np.inf)
    np.minimum.at(depth, robot[on_robot], np.asarray(dist_m)[touching][on_robot])
    return depth
