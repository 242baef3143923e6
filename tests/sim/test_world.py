import math

import numpy as np
import pytest

from mulvprl.errors import MulvprlError
from mulvprl.sim import (
    BODY_RADIUS,
    NAMED_WORLDS,
    ROUTE,
    WORLD_KINDS,
    Layout,
    Pose,
    collision_label,
    distance_ahead,
    generate_world,
    named_world,
)


def test_ray_distance_hits_the_walls_of_a_box(box):
    d = box.ray_distance(np.array([1.0, 0.0]), np.array([0.0, math.pi / 2, math.pi, math.pi / 4]))
    np.testing.assert_allclose(d, [4.0, 5.0, 6.0, 4.0 * math.sqrt(2)], atol=1e-9)


def test_ray_distance_is_the_same_near_and_far(box):
    # rays longer than the near-segment radius are re-cast against all segments
    angles = np.linspace(-math.pi, math.pi, 37)
    d = box.ray_distance(np.array([-4.5, 0.2]), angles)
    assert np.all(np.isfinite(d)) and np.all(d > 0.0) and d.max() > 9.0


def test_clearance_and_collision(box):
    assert box.clearance(np.array([4.0, 0.0])) == pytest.approx(1.0)
    np.testing.assert_allclose(box.clearance(np.array([[0.0, 0.0], [0.0, 4.95]])), [5.0, 0.05])
    assert not box.collides(np.array([4.85, 0.0]))
    assert box.collides(np.array([4.95, 0.0]))
    assert box.collides(np.array([4.5, 0.0]), radius=0.6)


def test_progress_and_end_along_the_centreline(box):
    assert box.progress(np.array([0.0, 1.0])) == pytest.approx(4.0)
    np.testing.assert_allclose(box.progress(np.array([[-6.0, 0.0], [9.0, 3.0]])), [0.0, 8.0])
    assert not box.end_reached(np.array([3.0, 0.0]))
    assert box.end_reached(np.array([3.8, 0.0]))


def test_layout_walls_follow_the_drawn_room(room):
    d = room.ray_distance(np.array([1.0, 0.0]), np.array([0.0, math.pi / 2, math.pi]))
    np.testing.assert_allclose(d, [9.0, 2.0, 1.0], atol=0.06)


def test_obstacle_ahead_raises_the_collision_label():
    path = np.array([[1.0, 0.0], [9.0, 0.0]])
    pose = Pose(3.0, 0.0, 0.0)
    open_room = Layout()
    open_room.room((5.0, 0.0), (10.0, 4.0))
    blocked = Layout()
    blocked.room((5.0, 0.0), (10.0, 4.0))
    blocked.box((3.9, 0.05), (0.4, 0.4))  # its near face 0.7 m ahead, slightly off-axis
    rng = np.random.default_rng(0)
    free = open_room.build("open", pose, path, rng)
    hit = blocked.build("blocked", pose, path, rng)
    assert collision_label(free, pose) == 0
    assert collision_label(hit, pose) == 1
    assert float(distance_ahead(hit, pose.as_array())) == pytest.approx(0.7, abs=0.06)
    # the box is beside a pose that looks past it
    assert collision_label(hit, Pose(3.0, 1.0, 0.0)) == 0


def test_distance_ahead_sees_across_the_body_width(box):
    # a pillar of the world grazes the body edge but not the centre ray
    poses = np.array([[0.0, 0.0, 0.0], [4.0, 4.0, math.pi / 4]])
    d = distance_ahead(box, poses, half_width=BODY_RADIUS)
    assert d.shape == (2,)
    assert d[0] == pytest.approx(5.0, abs=1e-6)
    assert d[1] < math.sqrt(2.0)  # a corner: the side rays hit before the centre one


@pytest.mark.parametrize("name", NAMED_WORLDS)
def test_named_worlds_are_fixed_and_their_centreline_is_clear(name):
    world = named_world(name)
    again = named_world.__wrapped__(name)
    np.testing.assert_array_equal(world.segments, again.segments)
    np.testing.assert_array_equal(world.atlas, again.atlas)
    assert np.min(world.clearance(world.centreline)) > BODY_RADIUS + 0.15


def test_named_world_sizes_match_the_paper():
    assert 42.0 <= named_world("corridor1").length <= 50.0
    assert 45.0 <= named_world("corridor2").length <= 55.0
    seg = named_world("office").segments.reshape(-1, 2)
    np.testing.assert_allclose(seg.max(axis=0) - seg.min(axis=0), [6.0, 4.6], atol=0.1)


def test_unknown_names_are_user_errors():
    with pytest.raises(MulvprlError, match="corridor1"):
        named_world("corridor9")
    with pytest.raises(MulvprlError, match="kind"):
        generate_world(np.random.default_rng(0), kind="maze")


@pytest.mark.parametrize("kind", (*WORLD_KINDS, ROUTE))
def test_generated_worlds_vary_with_the_seed_and_keep_the_path_clear(kind):
    a = generate_world(np.random.default_rng(1), kind)
    b = generate_world(np.random.default_rng(1), kind)
    c = generate_world(np.random.default_rng(2), kind)
    np.testing.assert_array_equal(a.segments, b.segments)
    assert a.segments.shape != c.segments.shape or not np.allclose(a.segments, c.segments)
    for world in (a, c):
        assert np.min(world.clearance(world.centreline)) > BODY_RADIUS + 0.15
