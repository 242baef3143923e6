"""Labelled trajectories: perturbed expert steering flights and collision runs."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from mulvprl.sim.dynamics import BODY_RADIUS, DroneState, DynamicsParams, Pose, step_dynamics
from mulvprl.sim.expert import ExpertPilot
from mulvprl.sim.free_space import distance_ahead
from mulvprl.sim.world import World

COLLISION_THRESHOLD = 1.0  # metres ahead within the body's width
TTC_S = 2.5  # seconds to contact, for the `ttc` rule
FREE_VIEW_AHEAD = 3.0  # metres free ahead, at least, where a free-view flight starts
RECOVERY_START = (0.8, 2.5)  # metres to the wall or obstacle a recovery flight starts facing
# Metres ahead where the recorder's collision flights that start in open space begin: their
# negatives are open views, without which a policy has never seen a free corridor labelled "no
# collision" and reads every one as imminent danger.
OPEN_START = (3.0, 6.0)


@dataclass(frozen=True)
class Flight:
    """One trajectory: per frame the pose (x, y, yaw), forward speed and label."""

    world: str
    task: str  # "steering" or "collision"
    poses: np.ndarray  # (N, 3)
    speeds: np.ndarray  # (N,)
    labels: np.ndarray  # (N,) steering in [-1, 1], or 0/1 collision
    distance_ahead: np.ndarray | None = None  # (N,) collision flights only

    def __len__(self) -> int:
        return int(self.poses.shape[0])


def collision_label(
    world: World,
    pose: Pose,
    threshold: float = COLLISION_THRESHOLD,
    half_width: float = BODY_RADIUS,
) -> int:
    """1 when a wall or obstacle lies nearer than `threshold` straight ahead, else 0."""
    return int(distance_ahead(world, pose.as_array(), half_width) < threshold)


@dataclass(frozen=True)
class CollisionRule:
    """What makes a frame a collision frame.

    `distance`: what lies ahead is nearer than `threshold_m`. `ttc`: the time to contact,
    distance ahead / forward speed, is under `ttc_s`, at the frame's own speed, or at `speed_mps`
    when given (then it is the distance rule with threshold ttc_s · speed_mps). A drone that does
    not move forward has no time to contact: label 0.
    """

    kind: str = "distance"
    threshold_m: float = COLLISION_THRESHOLD
    ttc_s: float = TTC_S
    speed_mps: float | None = None

    def labels(self, ahead: np.ndarray, speeds: np.ndarray) -> np.ndarray:
        """(N,) int64 0/1 from the distances ahead (m) and forward speeds (m/s) of N frames."""
        ahead = np.asarray(ahead, dtype=np.float64)
        if self.kind == "distance":
            return (ahead < self.threshold_m).astype(np.int64)
        speed = np.asarray(speeds, dtype=np.float64) if self.speed_mps is None else self.speed_mps
        return (ahead < self.ttc_s * speed).astype(np.int64)  # d / v < ttc, v = 0 included

    def meta(self) -> dict:
        """The rule as meta.json states it (the distance rule as it always has)."""
        if self.kind == "distance":
            return {"collision_threshold_m": self.threshold_m}
        return {"collision_label": "ttc", "ttc_s": self.ttc_s, "flight_speed_mps": self.speed_mps}

    def relabel(self, flight: Flight) -> Flight:
        """The collision flight with its labels by this rule."""
        labels = self.labels(flight.distance_ahead, flight.speeds)
        return Flight(
            flight.world, flight.task, flight.poses, flight.speeds, labels, flight.distance_ahead
        )


def _flight(world: World, task: str, rows: list, ahead: list | None = None) -> Flight:
    arr = np.array(rows, dtype=np.float64).reshape(-1, 5)
    return Flight(
        world=world.name,
        task=task,
        poses=arr[:, :3],
        speeds=arr[:, 3],
        labels=arr[:, 4].astype(np.float32 if task == "steering" else np.int64),
        distance_ahead=None if ahead is None else np.array(ahead),
    )


def fly_steering(
    world: World,
    rng: np.random.Generator,
    n_frames: int,
    *,
    start: Pose | None = None,
    perturb: bool = True,
    params: DynamicsParams = DynamicsParams(),  # noqa: B008 (frozen)
    tie_break: str = "none",
) -> Flight:
    """Expert flight along the centreline; the label is the expert's clean command at each frame
    while the drone flies the command plus perturbations (swerves, speed changes, an offset
    start), so the data hold recoveries and not only perfect flight. `tie_break` is the
    expert's (`ExpertPilot`)."""
    expert = ExpertPilot(world, cruise_speed=float(rng.uniform(0.3, 0.6)), tie_break=tie_break)
    if start is None:
        s0 = rng.uniform(0.0, 0.85 * world.length)
        centre = world.point_at(s0)
        heading = world.heading_at(s0)
        room = max(0.0, float(world.clearance(centre)) - params.radius - 0.3)
        lateral = rng.uniform(-0.6, 0.6) * room
        start = Pose(
            float(centre[0] - lateral * math.sin(heading)),
            float(centre[1] + lateral * math.cos(heading)),
            float(heading + (rng.uniform(-0.4, 0.4) if perturb else 0.0)),
        )
    state = DroneState(start, speed=expert.cruise_speed)
    swerve, swerve_left = 0.0, 0
    rows: list[tuple[float, ...]] = []
    for _ in range(n_frames):
        pose = state.pose
        steer = expert.steering(pose)
        v_cmd, w_cmd = expert.command(pose)
        rows.append((pose.x, pose.y, pose.yaw, state.speed, steer))
        if perturb:
            if swerve_left <= 0 and rng.random() < 0.06:
                swerve = float(rng.choice([-1.0, 1.0]) * math.radians(rng.uniform(12.0, 32.0)))
                swerve_left = int(rng.integers(5, 16))
            if rng.random() < 0.02:
                expert.cruise_speed = float(rng.uniform(0.25, 0.6))
            if swerve_left > 0 and world.clearance(pose.xy) > params.radius + 0.3:
                w_cmd += swerve
            swerve_left -= 1
        state = step_dynamics(state, v_cmd, w_cmd, params, rng)
        if world.collides(state.pose.xy, params.radius) or world.end_reached(state.pose.xy):
            break
    return _flight(world, "steering", rows)


def _collision_start(
    world: World, rng: np.random.Generator, lo: float, hi: float, margin: float
) -> Pose | None:
    """A free pose facing a wall or obstacle between lo and hi metres away (rejection sampling)."""
    for _ in range(20):
        s = rng.uniform(0.0, world.length, 64)
        centre = world.point_at(s)
        heading = world.heading_at(s)
        lateral = rng.uniform(-1.0, 1.0, 64) * np.maximum(world.clearance(centre) - margin, 0.0)
        xy = centre + lateral[:, None] * np.stack([-np.sin(heading), np.cos(heading)], axis=1)
        poses = np.concatenate([xy, rng.uniform(-math.pi, math.pi, (64, 1))], axis=1)
        ahead = distance_ahead(world, poses)
        # facing a surface, not grazing an edge: turning 10° either way keeps it near
        turned = [distance_ahead(world, poses + np.array([0.0, 0.0, t])) for t in (-0.17, 0.17)]
        near = np.maximum(*turned) < 1.5 * ahead + 0.3
        ok = np.flatnonzero((world.clearance(xy) > margin) & (ahead > lo) & (ahead < hi) & near)
        if ok.size:
            x, y, yaw = poses[ok[0]]
            return Pose(float(x), float(y), float(yaw))
    return None


def fly_collision(
    world: World,
    rng: np.random.Generator,
    n_frames: int,
    *,
    threshold: float = COLLISION_THRESHOLD,
    start_range: tuple[float, float] = (1.2, 2.6),
    params: DynamicsParams = DynamicsParams(),  # noqa: B008 (frozen)
) -> Flight:
    """Fly nearly straight at a wall or obstacle from `start_range` metres away and stop just
    before it; frames nearer than `threshold` are labelled 1. The default start range keeps the
    two classes about even for the default threshold."""
    stop = float(rng.uniform(0.15, 0.35))
    start = _collision_start(world, rng, *start_range, params.radius + 0.25)
    if start is None:
        return _flight(world, "collision", [], [])
    v_cmd = float(rng.uniform(0.25, 0.5))
    drift = math.radians(rng.normal(0.0, 3.0))
    state = DroneState(start, speed=v_cmd)
    rows: list[tuple[float, ...]] = []
    ahead: list[float] = []
    for _ in range(n_frames):
        pose = state.pose
        d = float(distance_ahead(world, pose.as_array(), params.radius))
        if d < stop or world.collides(pose.xy, params.radius) or (ahead and d > ahead[0]):
            break  # close enough, touching, or drifted past what it was flying at
        rows.append((pose.x, pose.y, pose.yaw, state.speed, float(d < threshold)))
        ahead.append(d)
        w_cmd = drift + math.radians(rng.normal(0.0, 4.0))
        state = step_dynamics(state, v_cmd, w_cmd, params, rng)
    return _flight(world, "collision", rows, ahead)


def fly_recovery(
    world: World,
    rng: np.random.Generator,
    n_frames: int,
    *,
    start_range: tuple[float, float] = RECOVERY_START,
    params: DynamicsParams = DynamicsParams(),  # noqa: B008 (frozen)
    tie_break: str = "none",
) -> Flight:
    """A steering experiment that starts facing a wall or obstacle `start_range` metres away (any
    heading, as a collision run starts) and lets the perturbed expert turn back to the path.

    The expert's flights stay near the centreline, so without these a steering head has never
    seen a wall close ahead and says ~0 there: a policy halted in front of one neither moves nor
    turns. The labels are the expert's steering at each pose, as in `fly_steering`."""
    start = _collision_start(world, rng, *start_range, params.radius + 0.25)
    if start is None:
        return _flight(world, "steering", [])
    return fly_steering(world, rng, n_frames, start=start, params=params, tie_break=tie_break)


def _free_view_start(
    world: World, rng: np.random.Generator, min_ahead: float, margin: float
) -> Pose | None:
    """A free pose near the centreline with at least `min_ahead` metres free ahead: half the
    candidates face along the path (down the corridor), half any way (across a room)."""
    best, best_ahead = None, -1.0
    for _ in range(10):
        s = rng.uniform(0.0, 0.85 * world.length, 64)
        centre = world.point_at(s)
        heading = world.heading_at(s)
        lateral = rng.uniform(-0.6, 0.6, 64) * np.maximum(world.clearance(centre) - margin, 0.0)
        xy = centre + lateral[:, None] * np.stack([-np.sin(heading), np.cos(heading)], axis=1)
        yaw = np.where(
            np.arange(64) % 2 == 0,
            heading + rng.uniform(-0.4, 0.4, 64),
            rng.uniform(-math.pi, math.pi, 64),
        )
        poses = np.concatenate([xy, yaw[:, None]], axis=1)
        ahead = np.where(world.clearance(xy) > margin, distance_ahead(world, poses), -1.0)
        ok = np.flatnonzero(ahead >= min_ahead)
        if ok.size:
            return Pose(*map(float, poses[ok[0]]))
        if ahead.max() > best_ahead:
            best, best_ahead = Pose(*map(float, poses[int(ahead.argmax())])), float(ahead.max())
    return best if best_ahead > 0.0 else None


def fly_free_view(
    world: World,
    rng: np.random.Generator,
    n_frames: int,
    *,
    min_ahead: float = FREE_VIEW_AHEAD,
    threshold: float = COLLISION_THRESHOLD,
    params: DynamicsParams = DynamicsParams(),  # noqa: B008 (frozen)
    tie_break: str = "none",
) -> Flight:
    """A collision experiment that is not a run at a wall: the perturbed expert flies on along
    the free space from a pose with `min_ahead` metres free ahead. Its frames show the long free
    vistas (down corridors, across rooms) that runs at a wall never show, mostly labelled 0;
    where the flight nears a wall, the label says so (frames nearer than `threshold` are 1)."""
    start = _free_view_start(world, rng, min_ahead, params.radius + 0.25)
    if start is None:
        return _flight(world, "collision", [], [])
    steer = fly_steering(world, rng, n_frames, start=start, params=params, tie_break=tie_break)
    ahead = distance_ahead(world, steer.poses, params.radius)
    return Flight(
        world=world.name,
        task="collision",
        poses=steer.poses,
        speeds=steer.speeds,
        labels=(ahead < threshold).astype(np.int64),
        distance_ahead=ahead,
    )
