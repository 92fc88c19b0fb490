"""The room a placement leaves (skills.packing), on hand-built rasters."""

import numpy as np

from skills import packing


def test_largest_square_of_an_empty_region_is_its_shorter_side():
    free = packing.free_raster(np.array([0.22, 0.19]), np.zeros((0, 2)), np.zeros((0, 2)))
    assert free.shape == (44, 38)
    assert abs(packing.largest_square(free) - 0.37) < 0.011  # 38 cells, less the odd-side rounding


def test_an_object_in_the_middle_leaves_less_room_than_one_aside():
    half = np.array([0.22, 0.19])
    free = packing.free_raster(half, np.zeros((0, 2)), np.zeros((0, 2)))
    remote = np.array([0.03, 0.08])  # half extents (m) of a remote control's footprint
    middle = packing.shortfall(free, half, -remote, remote)
    aside = packing.shortfall(free, half, np.array([-0.22, -0.08]), np.array([-0.16, 0.08]))
    assert middle > 0.0 and aside == 0.0


def test_obstacles_take_their_cells_and_a_full_region_has_no_room():
    half = np.array([0.1, 0.1])
    lo, hi = packing.local_boxes(np.array([[0.9, 1.9]]), np.array([[1.1, 2.1]]), np.array([1.0, 2.0, 0.5]), np.eye(3))
    free = packing.free_raster(half, lo, hi)
    assert not free.any() and packing.largest_square(free) == 0.0
    assert packing.shortfall(free, half, np.zeros(2), np.zeros(2)) == packing.ROOM_WEIGHT * packing.ROOM_WANTED


def test_boxes_turn_into_the_region_frame():
    quarter = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])  # region x along world y
    lo, hi = packing.local_boxes(np.array([[0.0, 0.0]]), np.array([[0.2, 0.1]]), np.zeros(3), quarter)
    np.testing.assert_allclose(lo[0], [0.0, -0.2], atol=1e-12)
    np.testing.assert_allclose(hi[0], [0.1, 0.0], atol=1e-12)


def test_the_room_wanted_is_the_largest_object_a_host_receives_with_its_clearance():
    from embodied.scene.catalog import PROP_CLASSES

    plate, book = PROP_CLASSES["plate"], PROP_CLASSES["book"]
    assert "sink" in plate.hosts and "nightstand" in book.hosts
    assert packing.wanted_room("sink") >= 2 * plate.size[0] + packing.ROOM_SLACK - 1e-9  # a dish's room, at least
    assert packing.wanted_room("sink") < packing.wanted_room("nightstand") == packing.ROOM_WANTED  # a book's is capped
    assert packing.wanted_room("no-such-furniture") == packing.ROOM_WANTED
